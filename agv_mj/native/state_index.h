// The state vector's layout (analytic.h): the body's pose and speeds, then the steering states.
#ifndef AGV_MJ_STATE_INDEX_H_
#define AGV_MJ_STATE_INDEX_H_

#define IX 0
#define IY 1
#define ITH 2
#define IPHI 3
#define IU 4
#define IV 5
#define IP 6
#define IR 7

#endif  // AGV_MJ_STATE_INDEX_H_
