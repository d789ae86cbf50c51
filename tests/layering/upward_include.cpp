// Must not compile: the volume module includes the renderer, which sits above it.
#include "volume/volume.h"
#include "render/mpr.h"
