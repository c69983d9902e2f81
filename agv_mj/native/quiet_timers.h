// MuJoCo's profiler timers off during agv-mj's C loops (quiet_timers.c).
#ifndef AGV_MJ_QUIET_TIMERS_H
#define AGV_MJ_QUIET_TIMERS_H

void agv_timers_off(void);
void agv_timers_on(void);

#endif
