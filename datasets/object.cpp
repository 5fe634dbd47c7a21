#include "datasets/object.h"
