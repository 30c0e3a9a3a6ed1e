# Writes a C++ source that defines `const char SYMBOL[]` (namespace rigcal) holding the bytes of a
# text file, so that a library carries the text itself and needs no file at run time. Run by
# rigcal_embed_text() (RigcalEmbedText.cmake) at build time:
#   cmake -DINPUT=FILE -DOUTPUT=FILE.cc -DSYMBOL=kName [-DFORBIDDEN=TEXT] -P cmake/embed_text.cmake
# The text goes in as one raw string literal. A text holding the literal's closing delimiter, or
# FORBIDDEN (e.g. "</script" for a text that goes inside an HTML <script> element), stops the build.
cmake_minimum_required(VERSION 3.25)
foreach(var INPUT OUTPUT SYMBOL)
  if(NOT ${var})
    message(FATAL_ERROR "embed_text.cmake: ${var} not given")
  endif()
endforeach()
file(READ "${INPUT}" text)
set(delimiter "rigcal_embed")
string(FIND "${text}" ")${delimiter}\"" at)
if(NOT at EQUAL -1)
  message(FATAL_ERROR "${INPUT} holds \")${delimiter}\"\", which would end the raw string literal")
endif()
if(FORBIDDEN)
  string(FIND "${text}" "${FORBIDDEN}" at)
  if(NOT at EQUAL -1)
    message(FATAL_ERROR "${INPUT} holds \"${FORBIDDEN}\" at byte ${at}")
  endif()
endif()
file(WRITE "${OUTPUT}.tmp" "// Generated at build time by cmake/embed_text.cmake from ${INPUT}: do not edit.
namespace rigcal {
extern const char ${SYMBOL}[];
const char ${SYMBOL}[] = R\"${delimiter}(${text})${delimiter}\";
}  // namespace rigcal
")
file(RENAME "${OUTPUT}.tmp" "${OUTPUT}")
