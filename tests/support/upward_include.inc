// Input of the ctest module_layers_*: a file of a low module that includes a
// higher one (never compiled).
#include "psfm/core/types.h"
#include "psfm/pipeline/reconstruct.h"
