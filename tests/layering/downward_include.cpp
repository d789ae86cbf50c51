// Compiles: the volume module includes core, below it.
#include "core/error.h"
#include "volume/volume.h"
