# CLI11's --help as help2man reads it (cmake/RigcalManPages.cmake); every other line is printed as
# it is.
#
# CLI11 pads an option's names and type to the description's column, indent + 28; a description
# that does not fit after them starts the next line, in that column. One exactly a column short is
# followed by a single space and its description on the same line, which help2man, splitting an
# option from its description at two spaces, would take for part of the option
# ("--wait-still FLOAT:POSITIVE capture_*: ..."): such a line gets a second space.
#
# --help-all lists each subcommand as its name at column 0, its description and "Options:"
# indented, then its options. help2man makes a subsection of a line at column 0 that ends in a
# colon: the name becomes "NAME options:", followed by its description; the "Subcommands:" line
# above them, which would head an empty subsection, goes.
function subcommand_at(k) {
  return line[k] ~ /^[a-z][a-z0-9_-]*$/ && line[k + 1] ~ /^  [^ ]/ && line[k + 2] == "  Options:"
}
{ line[NR] = $0 }
END {
  for (k = 1; k <= NR; ++k) {
    if (line[k] == "Subcommands:" && subcommand_at(k + 1)) continue
    if (subcommand_at(k)) {
      print line[k] " options:"
      print line[k + 1]
      k += 2
      continue
    }
    text = line[k]
    indent = match(text, /[^ ]/) - 1
    if (indent >= 0 && substr(text, indent + 1, 1) == "-" && substr(text, indent + 27, 1) != " " &&
        substr(text, indent + 28, 1) == " " && substr(text, indent + 29, 1) !~ /^( |)$/ &&
        match(line[k + 1], /[^ ]/) - 1 != indent + 28) {
      text = substr(text, 1, indent + 28) " " substr(text, indent + 29)
    }
    print text
  }
}
