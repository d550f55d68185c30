#include "hood_cloth/mesh/mesh.h"
