/* What bindgen reads to generate the LCM bindings (see ../../build.rs). */
#include <lcm/lcm.h>
