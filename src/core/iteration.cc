#include "psfm/core/iteration.h"

namespace psfm {

const char* ToString(Termination termination) { return EnumToName(termination); }

}  // namespace psfm
