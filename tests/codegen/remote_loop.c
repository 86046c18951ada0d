/* A closed loop around a generated remote controller (prefix ctrl): the plant,
   a sensor channel with random delays and an actuator channel with random delays
   and random losses (the actuator applies the newest action that arrived and
   holds its input otherwise), and the generated ctrl_remote_step in between,
   which sees only the packets that arrived.

   The plant and the network come from macros (the test writes them):
     PLANT_VALUES, ACTION_VALUES   dimensions (as CTRL_REMOTE_PLANT_VALUES, ...)
     PLANT_STEP(x, u)              x := the plant's state one period later under input u
     X0, U0                        initializers of the initial state and input
     SENSOR_MAX_DELAY              measurement delays drawn in 0..SENSOR_MAX_DELAY periods
     SENSOR_LOSSES, SENSOR_LOSS_PERCENT (optional) at most SENSOR_LOSSES measurements lost in a row,
                                   each with this chance
     ACTUATOR_DELAY                an action sent at instant k drives the plant from k + ACTUATOR_DELAY on,
                                   or, with ACTUATOR_MIN_DELAY and ACTUATOR_MAX_DELAY instead, from
                                   k + d on, d drawn in that range (the newest arrived action wins)
     ACKS                          (optional) each measurement packet carries the input applied over the
                                   period before it was taken (ACK_OF(t): that period's instant, t - 1)
     ACTUATOR_LOSSES, LOSS_PERCENT at most ACTUATOR_LOSSES actions lost in a row, each with this chance
     TARGETS, TARGET_LO, TARGET_HI boxes (TARGETS x PLANT_VALUES) to visit
     END_INSIDE                    (optional) every run must end inside target 0 (reach and stay)
   Usage: remote_loop RUNS STEPS VISITS SEED. Every run must get an action at every
   step and enter every target at least VISITS times; exit 0 then. */
#include "ctrl_remote.h"

#ifndef ACTUATOR_MIN_DELAY
#define ACTUATOR_MIN_DELAY ACTUATOR_DELAY
#define ACTUATOR_MAX_DELAY ACTUATOR_DELAY
#endif

#ifndef SENSOR_LOSSES
#define SENSOR_LOSSES 0
#define SENSOR_LOSS_PERCENT 0
#endif

#ifndef ACK_OF
#define ACK_OF(t) ((t) - 1)
#endif

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static unsigned long long state = 88172645463325252ull;
static unsigned draw(unsigned n) {
  state ^= state << 13;
  state ^= state >> 7;
  state ^= state << 17;
  return (unsigned)(state % n);
}

static const double target_lo[TARGETS][PLANT_VALUES] = TARGET_LO;
static const double target_hi[TARGETS][PLANT_VALUES] = TARGET_HI;

static int inside(const double* x, int t) {
  int i;
  for (i = 0; i < PLANT_VALUES; ++i) {
    if (x[i] < target_lo[t][i] - 1e-9 || x[i] > target_hi[t][i] + 1e-9) return 0;
  }
  return 1;
}

#define MAX_STEPS 100000
static ctrl_remote controller;
static double history[MAX_STEPS][PLANT_VALUES];
static unsigned arrival[MAX_STEPS];
static double sent[MAX_STEPS][ACTION_VALUES];
static int delivered[MAX_STEPS];
static unsigned actuator_delay[MAX_STEPS];
static double applied_over[MAX_STEPS][ACTION_VALUES]; /* the input from instant k to k + 1 */

int main(int argc, char** argv) {
  int runs, steps, visits, run, failures = 0, short_runs = 0;
  const double x0[PLANT_VALUES] = X0, u0[ACTION_VALUES] = U0;
  if (argc != 5) {
    fprintf(stderr, "usage: remote_loop RUNS STEPS VISITS SEED\n");
    return 2;
  }
  runs = atoi(argv[1]);
  steps = atoi(argv[2]);
  visits = atoi(argv[3]);
  state += (unsigned long long)atoll(argv[4]) * 2654435761ull;
  if (steps <= 0 || steps > MAX_STEPS) return 2;
  for (run = 0; run < runs; ++run) {
    double x[PLANT_VALUES], applied[ACTION_VALUES];
    int k, t, lost_in_a_row = 0, sensor_lost_in_a_row = 0, seen[TARGETS], was[TARGETS], failed = 0;
    memcpy(x, x0, sizeof x);
    memcpy(applied, u0, sizeof applied);
    memset(seen, 0, sizeof seen);
    memset(was, 0, sizeof was);
    if (ctrl_remote_init(&controller, x0, u0) != 1) {
      fprintf(stderr, "run %d: init failed\n", run);
      return 1;
    }
    for (k = 0; k < steps && !failed; ++k) {
      ctrl_packet in[SENSOR_MAX_DELAY + 1];
      unsigned n = 0;
      int status;
      double action[ACTION_VALUES];
      for (t = 0; t < TARGETS; ++t) {
        const int now = inside(x, t);
        if (now && !was[t]) ++seen[t];
        was[t] = now;
      }
      /* The sensor: this instant's measurement, delayed; deliver what is due now. */
      memcpy(history[k], x, sizeof x);
      arrival[k] = (unsigned)k + draw(SENSOR_MAX_DELAY + 1);
      if (SENSOR_LOSSES > 0 && sensor_lost_in_a_row < SENSOR_LOSSES && (int)draw(100) < SENSOR_LOSS_PERCENT) {
        arrival[k] = (unsigned)-1; /* lost */
        ++sensor_lost_in_a_row;
      } else {
        sensor_lost_in_a_row = 0;
      }
      for (t = k - SENSOR_MAX_DELAY; t <= k; ++t) {
        if (t < 0 || arrival[t] != (unsigned)k) continue;
        in[n].taken_at = (uint64_t)t;
        memcpy(in[n].state, history[t], sizeof history[t]);
        in[n].acknowledged = 0;
#ifdef ACKS
        if (t >= 1) {
          in[n].acknowledged = 1;
          memcpy(in[n].applied, applied_over[ACK_OF(t)], sizeof in[n].applied);
        }
#endif
        ++n;
      }
      status = ctrl_remote_step(&controller, in, n, action);
      if (status != CTRL_REMOTE_ACTION) {
        fprintf(stderr, "run %d, step %d: the remote controller answered %d\n", run, k, status);
        failed = 1;
        break;
      }
      memcpy(sent[k], action, sizeof action);
      /* The actuator channel: lose the packet, at most ACTUATOR_LOSSES in a row. */
      delivered[k] = !(lost_in_a_row < ACTUATOR_LOSSES && (int)draw(100) < LOSS_PERCENT);
      lost_in_a_row = delivered[k] ? 0 : lost_in_a_row + 1;
      actuator_delay[k] = ACTUATOR_MIN_DELAY;
      if (ACTUATOR_MAX_DELAY > ACTUATOR_MIN_DELAY) actuator_delay[k] += draw(ACTUATOR_MAX_DELAY - ACTUATOR_MIN_DELAY + 1);
      /* The newest action that has reached the actuator by now drives [k, k+1); u0 until the
         first is due; with none, the actuator holds its input. */
      for (t = k - ACTUATOR_MIN_DELAY; t >= k - ACTUATOR_MAX_DELAY; --t) {
        if (t < 0) {
          memcpy(applied, u0, sizeof applied);
          break;
        }
        if (delivered[t] && (int)actuator_delay[t] <= k - t) {
          memcpy(applied, sent[t], sizeof applied);
          break;
        }
      }
      memcpy(applied_over[k], applied, sizeof applied);
      PLANT_STEP(x, applied);
    }
    for (t = 0; t < TARGETS && !failed; ++t) {
      if (seen[t] < visits) ++short_runs;
    }
#ifdef END_INSIDE
    if (!failed && !inside(x, 0)) {
      fprintf(stderr, "run %d ends outside target 0\n", run);
      ++short_runs;
    }
#endif
    failures += failed;
  }
  printf("%d runs of %d steps: %d without an action, %d with too few visits\n", runs, steps, failures, short_runs);
  return failures || short_runs ? 1 : 0;
}
