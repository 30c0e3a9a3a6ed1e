#include "rigcal/calib/geometry/board_numbering.h"

namespace rigcal {

std::string board_orientation_problem(int cols, int rows) {
  if ((cols + rows) % 2 == 1) return {};
  const std::string b = std::to_string(cols) + "x" + std::to_string(rows);
  return "a " + b + " board (" + ((cols % 2 == 0) ? "even x even" : "odd x odd") +
         " inner corners) looks the same turned by half a turn, so cameras on different sides "
         "cannot agree on corner ids; use a board with one odd and one even inner-corner count "
         "(e.g. " +
         std::to_string(cols) + "x" + std::to_string(rows + 1) +
         ") for global sets, or detect it for intrinsic sets only";
}

}  // namespace rigcal
