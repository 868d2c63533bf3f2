# yaml-language-server: $schema=../schemas/mission.schema.json
#
# The Fig. 20 test of the 000 paper (§IV-B): "the target was placed close to the vehicle so
# that the vehicle went backward until the wall was found ... the repulsion behavior became
# active and stopped the control action of the tracking behavior. ... The vehicle stopped
# between the target and the wall of the tank." Following is learned first (as in
# uris_follow), then the target is brought close to the vehicle, whose back is to the wall.
name: uris_wall
description: >-
  Hybrid coordination between repulsion and a learned following behavior: the target comes
  close, the vehicle backs toward the wall, and repulsion stops it short of the wall.
vehicle: uris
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
  wall_avoidance:
    type: repulsion
    safety_distance: 0.2         # assumption (as in uris_follow)
    influence_distance: 0.55     # assumption (as in uris_follow)
    lookahead: 0.0               # assumption (as in uris_follow): from the position alone
  target_following:
    type: sonql
    activation: {when: target_seen}   # Table 1 (001/002)
    dofs:
      x:
        state: [f_x, df_x]
        action: {range: [-1.0, 1.0], resolution: 21}
        reward:
          regions:               # Table 1 (001/002), X DOF
            - {variable: f_x, interval: [0.1, 0.4], reward: 1}
            - {variable: f_x, interval: [0.4, 0.5], reward: 0}
            - {variable: f_x, interval: [0.0, 0.1], reward: 0}
          default: -1
          lost: -1               # assumption (the papers are silent): losing the target
                                 # is a sample too, (s, a, -1, s), or pushing it out of view
                                 # would cost nothing the learner sees
        sonql:                   # Table 1: alpha 0.1, gamma 0.9, epsilon 0.3, 6 neurons, 50 samples
          alpha: 0.1
          gamma: 0.9
          epsilon: 0.3
          hidden: [6]
          database: {size: 50, density: 0.1}   # density: assumption
      yaw:
        state: [f_y, df_y]
        action: {range: [-1.0, 1.0], resolution: 21}
        reward:
          regions:               # Table 1 (001/002), yaw DOF
            - {variable: f_y, interval: [-0.2, 0.2], reward: 1}
            - {variable: f_y, interval: [-0.4, 0.4], reward: 0}
          default: -1
          lost: -1               # assumption, as for x
        sonql:
          alpha: 0.1
          gamma: 0.9
          epsilon: 0.3
          hidden: [6]
          database: {size: 50, density: 0.1}
  target_recovery:
    type: recovery
    complement_of: target_following   # 000 §IV-A: activation contrary to following's
    yaw_rate: 0.5                # assumption (as in uris_follow)
    back_off: 0.5                # assumption (as in uris_follow): reverse if lost too close

# 000 §IV-B's four behaviors but teleoperation (assumption: no operator command in this test,
# and a behavior with nothing to carry out would never act)
priority: [wall_avoidance, target_following, target_recovery]
coordinator: {type: hybrid, k: 2}   # 001 §2: k = 2

tasks:
  - name: learn_yaw              # 000 §IV-B: yaw learned in 200 iterations (60 s)
    learn: [target_following.yaw]
    idle: [target_following.x]   # X has not been learned yet: it stays still
    events:                      # the target holds still, also after a restart (below)
      - at: 0.0
        target_motion: {type: static}
    # Learning goes on until the mean of the last 40 rewards reaches 0.8, twice the papers'
    # 20-reward window, so that a lucky run of rewards does not end it; the summary still
    # reports the iteration at which the 20-reward mean first reached 0.8 (REFERENCE §3).
    until: [{converged: {dof: target_following.yaw, window: 40}}]
    timeout: 150                 # 500 iterations at 0.3 s
    relearn: true                # as in uris_follow.yaml: a retry or a restart starts over
    retries: 1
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
    # unassisted: ends only at a step where the repulsion is off (as in uris_follow.yaml)
    until: [{converged: {dof: target_following.x, window: 40, unassisted: true}}]
    timeout: 1200                # as in uris_follow.yaml
    relearn: true                # as in uris_follow.yaml: yaw and X taught again when X
    on_failure: {restart_from: learn_yaw}   # cannot learn (5 of seeds 0-5119, as there)
  - name: target_close           # Fig. 20: "the target was placed close to the vehicle so
    events:                      # that the vehicle went backward until the wall was found"
      - at: 0.0                  # assumption: brought to 0.5 m from the vehicle at 10 cm/s
        target_motion: {type: approach, distance: 0.5, speed: 0.1}
    until: [{duration: 60}]
    abort: [{collision: true}]
    # the bar held to here for Fig. 20: minimum distance > 0.05 m, no collision (the abort
    # above); X, held back by the wall by design, has none; `missionkit sweep` counts it
    expect: {min_wall_distance: 0.05}
