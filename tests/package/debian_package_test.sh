#!/usr/bin/env bash
# The Debian package built from this build directory (scripts/package): its name and version, its
# contents (every tool with its man page, the udev rule, the systemd unit, the sysctl file, docs),
# its maintainer scripts, lintian with no error and no warning, and the extracted package itself:
# every man page rendered by man without a warning, every tool's --version, the Python module
# imported by Debian's python3, the unit through systemd-analyze verify, and the fake-rig demo's
# calibration step run with the extracted rigcal-run on a session rendered by the extracted
# rigcal-sim, its report carrying its scripts.
#
#   debian_package_test.sh SOURCE_DIR BUILD_DIR VERSION TOOL...
set -euo pipefail
src=$1 build=$2 version=$3
shift 3
tools=("$@")
work=$(mktemp -d "${TMPDIR:-/tmp}/rigcal-package-XXXXXX")
trap 'rm -rf "$work"' EXIT
failures=0
fail() { echo "FAIL: $*" >&2; failures=$((failures + 1)); }
step() { echo "== $*"; }
seconds() { echo "$(( $(date +%s%N) / 1000000 ))"; }

step "scripts/package $build"
t0=$(seconds)
deb=$("$src/scripts/package" "$build" "$work/out" | tail -n 1)
echo "built $(basename "$deb") in $(( ($(seconds) - t0) / 1000 )) s"
arch=$(dpkg --print-architecture)
[ "$(basename "$deb")" = "rigcal_${version}_${arch}.deb" ] || fail "package file name $(basename "$deb")"
[ "$(dpkg-deb -f "$deb" Package)" = rigcal ] || fail "Package: $(dpkg-deb -f "$deb" Package)"
[ "$(dpkg-deb -f "$deb" Version)" = "$version" ] || fail "Version: $(dpkg-deb -f "$deb" Version), project() says $version"
depends=$(dpkg-deb -f "$deb" Depends)
echo "Depends: $depends"
# dpkg-shlibdeps' libraries (libc6 is in every one) beside the postinst's adduser.
for dep in adduser libc6 libaravis-0.8-0 libdeflate0 libopencv-core406 libsystemd0 python3 python3-numpy; do
  grep -Eq "(^|, )$dep( |,|$)" <<< "$depends" || fail "Depends lacks $dep"
done

step "dpkg-deb -c"
dpkg-deb -c "$deb" > "$work/contents"
paths=$(awk '{print $6}' "$work/contents")
expect_file() {
  local path=$1 mode=$2
  local line
  line=$(awk -v p="$path" '$6 == p' "$work/contents")
  [ -n "$line" ] || { fail "$path is not in the package"; return; }
  [ "${line%% *}" = "$mode" ] || fail "$path has mode ${line%% *}, not $mode"
  grep -q ' root/root ' <<< "$line" || fail "$path is not owned by root/root"
}
for tool in "${tools[@]}"; do expect_file "./usr/bin/$tool" -rwxr-xr-x; done
shipped_tools=$(grep '^\./usr/bin/.' <<< "$paths" | sed 's|^\./usr/bin/||' | sort | tr '\n' ' ')
wanted_tools=$(printf '%s\n' "${tools[@]}" | sort | tr '\n' ' ')
[ "$shipped_tools" = "$wanted_tools" ] || fail "usr/bin holds [$shipped_tools], the build has [$wanted_tools]"
# Every program its man page (Debian policy 12.1), compressed as lintian wants, and no page without
# its program.
for tool in "${tools[@]}"; do expect_file "./usr/share/man/man1/$tool.1.gz" -rw-r--r--; done
man_pages=$(grep '^\./usr/share/man/.' <<< "$paths" | grep -v '/$' | sed 's|^\./usr/share/man/man1/||; s|\.1\.gz$||' | sort | tr '\n' ' ')
[ "$man_pages" = "$wanted_tools" ] || fail "usr/share/man holds [$man_pages], usr/bin [$wanted_tools]"
for f in ./usr/lib/udev/rules.d/70-rigcal-basler-usb.rules ./usr/lib/systemd/system/rigcal-acquire.service \
         ./usr/lib/sysctl.d/60-rigcal-gige.conf ./usr/lib/modprobe.d/rigcal-usbfs.conf \
         ./usr/share/doc/rigcal/copyright ./usr/share/doc/rigcal/changelog.gz ./usr/share/doc/rigcal/README.md \
         ./usr/share/doc/rigcal/docs/daemon.md ./usr/share/doc/rigcal/docs/install.md \
         ./usr/share/doc/rigcal/examples/paper-rig.yaml; do
  expect_file "$f" -rw-r--r--
done
dpkg-deb -e "$deb" "$work/control"
for script in postinst prerm postrm; do
  [ -x "$work/control/$script" ] || fail "maintainer script $script missing or not executable"
  sh -n "$work/control/$script" || fail "maintainer script $script does not parse"
done

step "lintian"
t0=$(seconds)
status=0
lintian --fail-on error,warning --display-info "$deb" > "$work/lintian.txt" 2>&1 || status=$?
errors=$(grep -c '^E:' "$work/lintian.txt" || true)
warnings=$(grep -c '^W:' "$work/lintian.txt" || true)
echo "lintian: $errors errors, $warnings warnings, $(grep -c '^I:' "$work/lintian.txt" || true) notes" \
  "in $(( ($(seconds) - t0) / 1000 )) s"
sed 's/^/  /' "$work/lintian.txt"
[ "$status" -eq 0 ] || fail "lintian exit status $status"
[ "$errors" -eq 0 ] || fail "lintian: $errors errors"
[ "$warnings" -eq 0 ] || fail "lintian: $warnings warnings"
# What man and groff say about a page is a fault of the page at any level lintian gives it.
if grep -qE ': (groff-message|manpage-[a-z-]+) ' "$work/lintian.txt"; then fail "lintian finds fault with a man page"; fi

step "dpkg-deb -x; every man page rendered, --version of every tool"
dpkg-deb -x "$deb" "$work/root"
bin=$work/root/usr/bin
for tool in "${tools[@]}"; do
  # As lintian renders it (manpage-has-errors-from-man): any warning of man or groff fails.
  page=$work/root/usr/share/man/man1/$tool.1.gz
  text=$(LC_ALL=C.UTF-8 MANWIDTH=80 man --warnings -E UTF-8 -l "$page" 2> "$work/man.err") ||
    fail "man -l $tool.1.gz: exit status $?"
  [ ! -s "$work/man.err" ] || fail "man -l $tool.1.gz warns: $(cat "$work/man.err")"
  # The NAME line and examples of docs/man/$tool.h2m, the options of the tool's own --help.
  grep -Eq "^ *$tool +- " <<< "$text" || fail "$tool.1.gz has no NAME line '$tool - ...'"
  for section in DESCRIPTION OPTIONS "EXIT STATUS" EXAMPLES "SEE ALSO"; do
    grep -q "^$section" <<< "$text" || fail "$tool.1.gz has no $section section"
  done
  grep -q -- "--version" <<< "$text" || fail "$tool.1.gz lists no --version option"
done
echo "${#tools[@]} man pages render"
for tool in "${tools[@]}"; do
  out=$("$bin/$tool" --version 2>&1) || fail "$tool --version: exit status $?"
  [ "$out" = "$tool $version" ] || fail "$tool --version printed '$out', not '$tool $version'"
done

step "the Python module from the extracted package"
module=$(ls "$work/root/usr/lib/python3/dist-packages/"rigcal.cpython-*.so 2>/dev/null | head -n 1)
if [ -z "$module" ]; then
  fail "usr/lib/python3/dist-packages holds no rigcal module"
else
  PYTHONPATH=$work/root/usr/lib/python3/dist-packages /usr/bin/python3 -c \
    'import rigcal; assert "triangulate" in dir(rigcal.Calibration)' || fail "python3 cannot import $(basename "$module")"
  echo "imported $(basename "$module")"
fi

step "systemd-analyze verify"
if command -v systemd-analyze > /dev/null; then
  # The extracted unit, its ExecStart= pointed at the extracted binary (verify checks that it is
  # executable); it prints unknown or misspelt settings but exits 0 on them: any output fails.
  unit=$work/root/usr/lib/systemd/system/rigcal-acquire.service
  mkdir -p "$work/verify"
  sed "s|^ExecStart=/usr/bin/rigcal-acquire |ExecStart=$bin/rigcal-acquire |" "$unit" > "$work/verify/rigcal-acquire.service"
  grep -q "^ExecStart=$bin/rigcal-acquire " "$work/verify/rigcal-acquire.service" ||
    fail "the unit's ExecStart= does not start /usr/bin/rigcal-acquire"
  status=0
  systemd-analyze verify "$work/verify/rigcal-acquire.service" > "$work/verify.txt" 2>&1 || status=$?
  if [ "$status" -ne 0 ] || [ -s "$work/verify.txt" ]; then
    fail "systemd-analyze verify (exit status $status): $(cat "$work/verify.txt")"
  else
    echo "accepted"
  fi
else
  echo "skipped: systemd-analyze is not installed (Debian package systemd)"
fi

step "the demo's calibration step with the extracted rigcal-run"
# scripts/demo's step 3 (rigcal-run SESSION --out DIR --truth truth.yaml) on a session of the
# packaged example rig, rendered with fewer sets than the demo's: rendering is most of the time.
examples=$work/root/usr/share/doc/rigcal/examples
"$bin/rigcal-sim" render --rig "$examples/paper-rig.yaml" --out "$work/session" --sets 8 --intrinsic-sets 4 \
  --seed 1 --truth "$work/truth.yaml" > "$work/sim.log" 2>&1 || { cat "$work/sim.log"; fail "rigcal-sim render"; }
t0=$(seconds)
status=0
"$bin/rigcal-run" "$work/session" --out "$work/calibration" --truth "$work/truth.yaml" > "$work/run.log" 2>&1 || status=$?
cat "$work/run.log"
echo "rigcal-run: exit status $status after $(( ($(seconds) - t0) / 1000 )) s"
[ "$status" -eq 0 ] || fail "rigcal-run exit status $status"
# Chart.js is compiled in: the extracted rigcal-run writes it into the report, needing no file of
# libjs-chart.js (a build dependency only).
grep -q 'Chart.js v' "$work/calibration/report/index.html" || fail "the report does not carry Chart.js"
# The one version, recorded by the extracted tools in the files they wrote.
for f in "$work/session/session.yaml" "$work/calibration/calibration.yaml"; do
  grep -Eq "^ *rigcal_version: \"?$version\"?$" "$f" || fail "$f does not record rigcal_version $version"
done

if [ "$failures" -gt 0 ]; then
  echo "$failures failures" >&2
  exit 1
fi
echo "all checks passed"
