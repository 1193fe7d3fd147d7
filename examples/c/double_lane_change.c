/* The paper's double lane change through corridor's C ABI (include/corridor.h): the three
 * callables are C functions, the planner alone knows the car. Build and run (from the
 * repository root, after `cargo build --release -p corridor-capi`):
 *   cc examples/c/double_lane_change.c -Icrates/corridor-capi/include -Ltarget/release \
 *      -lcorridor_capi -lm -o dlc && LD_LIBRARY_PATH=target/release ./dlc */
#include <math.h>
#include <stdio.h>
#include "corridor.h"

static double centre_y(double x, double *slope) { /* Falcone et al. (2007) */
  double z1 = 2.4 / 25.0 * (x - 27.19) - 1.2, z2 = 2.4 / 21.95 * (x - 56.46) - 1.2;
  *slope = 2.025 * (2.4 / 25.0) / (cosh(z1) * cosh(z1)) - 2.85 * (2.4 / 21.95) / (cosh(z2) * cosh(z2));
  return 2.025 * (1.0 + tanh(z1)) - 2.85 * (1.0 + tanh(z2));
}
static int speed(void *user, double x, double y, size_t k, double *v) { *v = 10.0; return 0; }
static int corridor(void *user, double x, double y, double s, CorridorSample *c) {
  double slope, cy = centre_y(x + s, &slope);
  *c = (CorridorSample){x + s, cy, atan(slope), 2.5, 2.5};
  return 0;
}
int main(void) {
  CorridorOptions options = corridor_options_default();
  options.deadline = CORRIDOR_DEADLINE_OFF; /* reproducible: no wall-clock budget */
  CorridorPlanner *planner;
  if (corridor_planner_new(&options, &planner) != CORRIDOR_STATUS_OK) return fprintf(stderr, "%s\n", corridor_last_error()), 1;
  CorridorCallables callables = {NULL, speed, corridor, NULL};
  CorridorState z = {0.0, 0.0, 0.0, 10.0};
  CorridorPlanInfo info;
  double worst = 0.0, slope; int fallbacks = 0;
  for (int i = 0; i < 160; i++) { /* 12 s of 0.075 s periods */
    if (corridor_planner_step(planner, &z, &callables, NULL, &info) != CORRIDOR_STATUS_OK) return fprintf(stderr, "%s\n", corridor_last_error()), 1;
    corridor_planner_simulate(planner, &z, &info.control, corridor_planner_dt(planner), &z);
    fallbacks += info.fallback;
    worst = fmax(worst, fabs(z.y - centre_y(z.x, &slope)));
  }
  printf("x %.12f y %.12f psi %.12f v %.12f max_offset %.12f fallbacks %d\n", z.x, z.y, z.psi, z.v, worst, fallbacks);
  corridor_planner_free(planner);
  return 0;
}
