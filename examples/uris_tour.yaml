# yaml-language-server: $schema=../schemas/mission.schema.json
#
# Beyond the papers: the mission language's guided behaviors and task endings, on URIS in
# the Girona tank. The vehicle goes to a start point, tours the tank by way-points (each
# task ends when its behavior is done), finds the target, learns to keep it centered in
# the image (yaw, as uris_follow's first task; run again if it times out, as an operator
# would) and watches it. Numbers without a source are this example's choices.
name: uris_tour
description: >-
  URIS transits to a start point, tours the tank, finds the target and learns to keep it
  centered (yaw), then watches it.
vehicle: uris
seed: 0

world:
  tank: {shape: cylinder, diameter: 4.5, depth: 1.2}   # 001 §4.1: 4.5 m diameter, 1.2 m deep
  hold_depth: 0.6              # 001 §4.1: planar motion at an intermediate depth
  vehicle:
    position: [1.2, 1.2, 0.6]
    yaw_deg: -135.0
  target:
    position: [0.0, 0.0, 0.6]
    motion: {type: static}

behaviors:
  wall_avoidance:              # as in uris_follow.yaml, but looking 2 s ahead (the default
                               # lookahead: on seeds 0-63 the same outcomes as with 0)
    type: repulsion
    safety_distance: 0.2
    influence_distance: 0.55
  go_to_start:
    type: transit
    goal: [-1.2, 0.0, 0.6]
    tolerance: 0.15
  tour:                        # a square of way-points 1.3 m from the center (0.95 m from
    type: navigation           # the wall: out of the repulsion's 0.55 m)
    waypoints:
      - [0.0, -1.3, 0.6]
      - [1.3, 0.0, 0.6]
      - [0.0, 1.3, 0.6]
      - [-1.2, 0.0, 0.6]
    tolerance: 0.2
  target_following:            # uris_follow.yaml's yaw DOF (Table 1 of 001/002)
    type: sonql
    activation: {when: target_seen}
    dofs:
      yaw:
        state: [f_y, df_y]
        action: {range: [-1.0, 1.0], resolution: 21}
        reward:
          regions:
            - {variable: f_y, interval: [-0.2, 0.2], reward: 1}
            - {variable: f_y, interval: [-0.4, 0.4], reward: 0}
          default: -1
          lost: -1
        sonql:
          alpha: 0.1
          gamma: 0.9
          epsilon: 0.3
          hidden: [6]
          database: {size: 50, density: 0.1}
  target_recovery:
    type: recovery
    complement_of: target_following
    yaw_rate: 0.5

priority: [wall_avoidance, go_to_start, tour, target_following, target_recovery]

tasks:
  - name: go_to_start
    behaviors: [wall_avoidance, go_to_start]
    until: [{done: go_to_start}]
    timeout: 120
  - name: tour
    behaviors: [wall_avoidance, tour]
    until: [{done: tour}]
    timeout: 300
  - name: find_target           # the recovery spins until the camera has the target
    behaviors: [wall_avoidance, target_recovery]
    until: [{target_seen: 3}]
    timeout: 60
  - name: learn_yaw
    behaviors: [wall_avoidance, target_following, target_recovery]
    learn: [target_following.yaw]
    until: [{converged: {dof: target_following.yaw, window: 40}}]
    timeout: 150
    retries: 1                  # a second 150 s if the first did not converge
  - name: watch
    behaviors: [wall_avoidance, target_following, target_recovery]
    until: [{duration: 30}]
