# yaml-language-server: $schema=../schemas/mission.schema.json
#
# URIS follows a target in the Girona water tank: the experiment of the 001 and 002 papers
# (and §IV-B of the 000 paper). Four behaviors coordinated by HHCN nodes; the target
# following behavior is learned online with SONQL, one DOF at a time as in the papers
# ("only one SONQL algorithm was learnt at a time", 001 §4.2).
name: uris_follow
description: >-
  URIS learns to follow a target with SONQL (yaw, then X), is pushed away by the operator,
  recovers the target, and follows it as it circles the tank.
vehicle: uris                    # built-in profile: missionkit/profiles/uris.yaml
seed: 0

world:
  tank:                          # 001 §4.1: "A water tank (4.5 m. diameter and 1.2 m. depth)"
    shape: cylinder
    diameter: 4.5
    depth: 1.2
  hold_depth: 0.6                # 001 §4.1: "moved only in the horizontal plane maintaining an
                                 # intermediate depth" (0.6 m = half the depth: our choice)
  vehicle:
    position: [-1.5, 0.0, 0.6]   # assumption: start 1.5 m from the target, facing it
    yaw_deg: 0.0
  target:                        # assumption: at the center (0.6 m deep), where the vehicle
    position: [0.0, 0.0, 0.6]    # has room on every side; 1.32 m from the camera: f_x = 0.66
    motion: {type: static}

behaviors:
  wall_avoidance:                # 000 §IV-B: preprogrammed repulsion "to avoid any physical
    type: repulsion              # damage to the vehicle", from the positioning system
    safety_distance: 0.2         # assumption: fully active 0.2 m from the wall
    influence_distance: 0.55     # assumption: starts acting 0.55 m from the wall (at 0.45 m
                                 # a vehicle turning at speed along it came within 0.048 m of
                                 # it in 1 of 384 seeds; 0.166 m at 0.55, learning unchanged)
    lookahead: 0.0               # assumption: the distance from the position alone (the
                                 # default, 2 s, reads the velocity too; it overrides X more:
                                 # on held-out 30720-32767 X followed in 2010/2048 with it,
                                 # 2030 with 1 s, 2035 with 0.5 s, 2039 with 0)
  teleoperation:                 # 000 §IV-B: commands from the operator's HMI (scripted here)
    type: teleoperation
  target_following:              # Table 1 of the 001/002 papers (000 Table II, of the same
                                 # experiment, gives 30 samples and 3 yaw neurons: 001/002's
                                 # 50 and 6 are used; the X reward is 001's, see uris.yaml)
    type: sonql
    activation: {when: target_seen}   # "if target detected a_r = 1; else a_r = 0"
    dofs:
      x:
        state: [f_x, df_x]       # "f_x: position, f_vx: derivative"
        action: {range: [-1.0, 1.0], resolution: 21}   # assumption: 21 actions over [-1, 1]
        reward:
          regions:               # "If 0.4 > f_x > 0.1: r = 1; if 0.5 > f_x > 0.4: r = 0;
            - {variable: f_x, interval: [0.1, 0.4], reward: 1}   #  if 0.1 > f_x > 0.0: r = 0;
            - {variable: f_x, interval: [0.4, 0.5], reward: 0}   #  else r = -1"
            - {variable: f_x, interval: [0.0, 0.1], reward: 0}
          default: -1
          lost: -1               # assumption (the papers are silent): losing the target
                                 # is a sample too, (s, a, -1, s), or pushing it out of view
                                 # would cost nothing the learner sees
        sonql:
          alpha: 0.1             # Table 1: alpha = 0.1
          gamma: 0.9             # Table 1: gamma = 0.9
          epsilon: 0.3           # Table 1: epsilon = 0.3
          hidden: [6]            # Table 1: layer 1: 6 neurons (tanh), layer 2: 1 neuron (linear)
          database:
            size: 50             # Table 1: database size = 50 samples
            density: 0.1         # assumption: the papers give no value for the density t
      yaw:
        state: [f_y, df_y]       # "f_y: position, f_vy: derivative"
        action: {range: [-1.0, 1.0], resolution: 21}
        reward:
          regions:               # "If |f_y| < 0.2: r = 1; else if |f_y| < 0.4: r = 0; else -1"
            - {variable: f_y, interval: [-0.2, 0.2], reward: 1}
            - {variable: f_y, interval: [-0.4, 0.4], reward: 0}
          default: -1
          lost: -1               # assumption, as for x
        sonql:
          alpha: 0.1             # Table 1
          gamma: 0.9             # Table 1
          epsilon: 0.3           # Table 1
          hidden: [6]            # Table 1: 6 neurons
          database: {size: 50, density: 0.1}   # Table 1: 50 samples; density: assumption
  target_recovery:               # 001 §4.1: "spun the robot in order to find the lost target"
    type: recovery
    complement_of: target_following   # 000 §IV-A: "activation level is contrary to" tracking's
    yaw_rate: 0.5                # assumption: half the maximum yaw rate
    back_off: 0.5                # assumption: a target lost too close (closer than the camera's
                                 # minimum range) is found again by reversing straight

# 001 Fig. 9 / 000 §IV-B: wall avoidance highest, then teleoperation, following, recovery.
priority: [wall_avoidance, teleoperation, target_following, target_recovery]

coordinator:
  type: hybrid
  k: 2                           # 001 §2: "a quadratic reduction k=2, can be applied to all
                                 # the coordination nodes"

tasks:
  - name: learn_yaw              # 000 §IV-B: yaw learned in 200 iterations (60 s)
    learn: [target_following.yaw]
    idle: [target_following.x]   # X has not been learned yet: it stays still
    events:                      # the target holds still (as it starts): said, so that a
      - at: 0.0                  # restart (below) teaches yaw on a still target again
        target_motion: {type: static}
    # Learning goes on until the mean of the last 40 rewards reaches 0.8, twice the papers'
    # 20-reward window, so that a lucky run of rewards does not end it; the summary still
    # reports the iteration at which the 20-reward mean first reached 0.8 (REFERENCE §3).
    until: [{converged: {dof: target_following.yaw, window: 40}}]
    timeout: 150                 # 500 iterations at 0.3 s
    relearn: true                # a retry or a restart teaches yaw anew, from fresh weights
    retries: 1                   # (no first pass of seeds 0-6143 needed it)
  - name: learn_x                # 000 §IV-B: X learned in 350 iterations (105 s)
    learn: [target_following.x]
    events:                      # assumption (the papers do not say how the target moved
      - at: 0.0                  # while X learned): it comes and goes along the line to the
        target_motion:           # vehicle, 0.4-1.4 m from its center at 10 cm/s: from the
                                 # camera 0.18 m ahead, f_x from -0.22 to 0.58 (a vehicle
                                 # that follows the retreat sees less of "too far", > 0.5)
          type: approach
          distance: 0.4
          retreat: 1.4
          speed: 0.1
    # unassisted (assumption: the papers' vehicle learned in the open): the task ends only
    # at a step where the wall's repulsion is off, not on rewards it helped to earn: along
    # the wall X can converge on reverse, the repulsion making the surge forward (X followed
    # in 3064/3069 of seeds 0-3071 with it, 3050/3068 without). It can take longer.
    until: [{converged: {dof: target_following.x, window: 40, unassisted: true}}]
    # 4000 iterations (assumption, as ODIN's 1200 s): with 400 s, 3 of seeds 0-3071 timed out
    # here, and 1 of them (2925) learns given longer; the papers' 350 iterations are measured
    timeout: 1200
    # assumption (the papers' operator would): an X that cannot learn in 1200 s learns
    # with a yaw that loses the moving target (taught on a still one: 712, 2411, 3967, 4392,
    # 4782 of seeds 0-5119, the target out of view most of the time); yaw and X are taught
    # again, from fresh weights (relearn), and the mission goes on (all five then succeed)
    relearn: true
    on_failure: {restart_from: learn_yaw}
  - name: teleoperation_push     # 002 §5: "the behavior was tested applying with the
    events:                      # teleoperation behavior, an action that moved the vehicle
      - teleoperate:             # away from the target"
          at: 0.0
          duration: 4.0          # assumption: the operator turns the vehicle ~90 degrees
          action: {yaw: 0.8}     # away from the target
    until: [{duration: 4.0}]
  - name: recover                # 000 §IV-B: "It can be seen ... how the target is recovered"
    until: [{target_seen: 10}]
    timeout: 60
    on_failure: {restart_from: learn_yaw}   # as learn_x's: 4717's yaw loses the target
  - name: follow_circle          # 001 §4.2 / Fig. 13: the target moved around the tank
    adapt:                       # 001 §3: the learning thread goes on while the behavior
      - target_following.yaw     # works; here from its greedy actions (no exploration),
      - target_following.x       # sweeping while the mean of the last 20 rewards is below
                                 # 0.95 (sonql.adapt_below; assumption: a policy that earns
                                 # its rewards is left alone)
    events:                      # assumption: a 0.8 m circle at 5 cm/s. Trailing ~0.9 m
      - at: 0.0                  # behind it, the vehicle stays within ~1.7 m of the center,
        target_motion: {type: circle, center: [0.0, 0.0], radius: 0.8, speed: 0.05, lead: true}
        # about where the repulsion begins (1.63 m); a vehicle outside a 1.2 m circle was
        # pressed into the wall's zone (X followed in 250/256 seeds, 253/256 with 0.8 m).
        # lead (assumption: as a person moving the target would): the target circles away
        # from the vehicle, not into one that has its back to the wall (X followed in
        # 3050/3068 of seeds 0-3071 with lead, 3028/3068 in a fixed sense)
    until: [{duration: 180}]
    expect:                      # the bar held to here, after 001 Fig. 13: the learned policies
      mean_reward:               # follow the circling target; `missionkit sweep` counts it
        target_following: {x: 0.7, yaw: 0.7}
