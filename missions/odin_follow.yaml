# yaml-language-server: $schema=../schemas/mission.schema.json
#
# ODIN follows a target (000 paper, §IV-A and Table I): two behaviors, tracking (learned
# with three SONQL learners, X, Y and Z) and recovery (preprogrammed), 0.8 s behavior period.
name: odin_follow
description: >-
  ODIN learns to track a target in X, Y and Z with SONQL (Table I of the 000 paper), then
  follows it along way-points.
vehicle: odin                    # built-in profile: missionkit/profiles/odin.yaml (0.8 s period)
seed: 0

world:
  tank:                          # assumption: the papers do not give the size of ODIN's pool
    shape: cylinder
    diameter: 8.0
    depth: 3.0
  vehicle:
    position: [-2.6, 0.0, 1.5]   # assumption: 2.6 m from the target, facing it
    yaw_deg: 0.0
  target:                        # assumption: near the center, right of and above the
    position: [0.0, 0.5, 1.2]    # vehicle's axis: from the camera (0.32 m ahead) f_x 0.14,
                                 # f_y 0.41, f_z -0.33 (r = 1, 0 and 0)
    motion: {type: static}

behaviors:
  wall_avoidance:                # not in the 000 paper's ODIN test (2 behaviors): added so
    type: repulsion              # that exploration cannot drive the vehicle into the wall
    safety_distance: 0.3         # assumption
    influence_distance: 0.8      # assumption
    vertical: true               # the surface and the floor too (ODIN learns heave)
    lookahead: 0.0               # assumption (as in uris_follow): from the position alone
  tracking:                      # Table I (000): "if target detected: a_i = 1; else a_i = 0"
    type: sonql
    activation: {when: target_seen}
    dofs:
      x:
        state: [f_x, df_x]       # Table I: inputs [f_x, f_x', a_R]
        action: {range: [-1.0, 1.0], resolution: 21}
        reward:
          regions:               # Table I: |f_x| < 0.15: 1; |f_x| < 0.4: 0; else -1
            - {variable: f_x, interval: [-0.15, 0.15], reward: 1}
            - {variable: f_x, interval: [-0.4, 0.4], reward: 0}
          default: -1
          lost: -1               # assumption (the papers are silent): losing the target
                                 # is a sample too, (s, a, -1, s), or pushing it out of view
                                 # would cost nothing the learner sees
        sonql:
          alpha: 0.05            # Table I: alpha = 0.05
          gamma: 0.9             # Table I: gamma = 0.9
          epsilon: 0.4           # Table I: epsilon = 0.4
          hidden: [6]            # Table I: layer 1: 6 neurons
          database: {size: 50, density: 0.1}   # Table I: up to 50 samples; density: assumption
          # sweeps_per_step unset: 27 a step from the 0.8 s period (10 per 0.3 s; assumption:
          # the learning thread's CPU per step grows with the period). Seeds 0-511: with 10,
          # 501/512 missions succeed and X converges within 350 iterations in 488; with 27,
          # 509 and 511
      y:
        state: [f_y, df_y]
        action: {range: [-1.0, 1.0], resolution: 21}
        reward:
          regions:               # Table I: |f_y| < 0.2: 1; |f_y| < 0.5: 0; else -1
            - {variable: f_y, interval: [-0.2, 0.2], reward: 1}
            - {variable: f_y, interval: [-0.5, 0.5], reward: 0}
          default: -1
          lost: -1               # assumption, as for x
        sonql:
          alpha: 0.05            # Table I
          gamma: 0.9
          epsilon: 0.4
          hidden: [3]            # Table I: layer 1: 3 neurons
          database: {size: 50, density: 0.1}
      z:
        state: [f_z, df_z]
        action: {range: [-1.0, 1.0], resolution: 21}
        reward:
          regions:               # Table I: |f_z| < 0.2: 1; |f_z| < 0.4: 0; else -1
            - {variable: f_z, interval: [-0.2, 0.2], reward: 1}
            - {variable: f_z, interval: [-0.4, 0.4], reward: 0}
          default: -1
          lost: -1               # assumption, as for x
        sonql:
          alpha: 0.05            # Table I
          gamma: 0.9
          epsilon: 0.4
          hidden: [3]            # Table I: layer 1: 3 neurons
          database: {size: 50, density: 0.1}
  recovery:                      # 000 §IV-A: "moves the vehicle horizontally and vertically";
    type: recovery               # "The activation level is contrary to that of the tracking"
    complement_of: tracking
    yaw_rate: 0.4                # assumption
    heave_amplitude: 0.3         # assumption: a vertical sweep while it turns
    back_off: 0.5                # assumption (as for URIS): reverse if the target was lost too close

priority: [wall_avoidance, tracking, recovery]   # 000 Fig. 9: tracking over recovery
coordinator: {type: hybrid, k: 2}

# 000 §IV-A: "learned in less than 350 iterations (280 s)". Each DOF learns until the mean
# of its last 40 rewards reaches 0.8 (twice the papers' 20-reward window, so that a lucky
# run of rewards does not end it; the summary reports the 20-reward convergence).
tasks:
  - name: learn_y
    learn: [tracking.y]
    idle: [tracking.x, tracking.z]
    until: [{converged: {dof: tracking.y, window: 40}}]
    # 1500 iterations at 0.8 s (assumption; the papers' 350 iterations are measured, not what
    # ends the task). With 560 s (700 iterations) 7 of seeds 0-3071 timed out here: a Y that
    # had not learned in the first minutes let the vehicle spiral out to the wall (X idle,
    # nothing holds the range) and learned there only after 370-630 iterations
    timeout: 1200
    # assumption (an operator would, as URIS's learn_yaw): a Y that has not learned in
    # 1200 s learns again from fresh weights, once, from where the vehicle is (held-out
    # seed 9630 of 8192-10239: Y never learns in the first 1200 s, mean reward -0.90;
    # taught again, it converges after 73 iterations and the mission succeeds)
    retries: 1
    relearn: true
  - name: learn_z
    learn: [tracking.z]
    adapt: [tracking.y]          # Y, learned, goes on learning from its greedy actions (as in
                                 # follow): a Y that converged on a lucky streak is corrected
                                 # here (seeds 0-1535 fail 4 times, 7 with Y greedy); adapting
                                 # Y and Z in learn_x as well made Y follow worse (rejected)
    idle: [tracking.x]
    events:                      # the target goes up and down (assumption: 1.0-2.0 m deep at
      - at: 0.0                  # 5 cm/s), so that "too high" and "too low" are both seen.
        target_motion:           # Level with it, the vehicle stays (nearly) out of the
          type: waypoints        # surface's and floor's repulsion (0.315 + 0.8 m: 1.12-1.88 m
          points: [[0.0, 0.5, 1.0], [0.0, 0.5, 2.0]]   # deep). From 0.6 m (the first version) a
          # target left near the surface when learn_z ended held the vehicle in the surface's
          # zone during learn_x; the repulsion's activation damps every DOF's action (one
          # activation per behavior), and X timed out in 5 of 1024 seeds (0 from 1.0 m)
          speed: 0.05
          loop: true
    until: [{converged: {dof: tracking.z, window: 40}}]
    timeout: 1200                # as learn_y
  - name: learn_x
    learn: [tracking.x]
    events:                      # the target comes and goes along the line to the vehicle,
      - at: 0.0                  # whichever way it faces after learning Y (assumption: 1-4 m
        target_motion:           # from it at 10 cm/s, f_x from -0.5 to +0.7: "too far" is
          type: approach         # learned too, as the follow task needs; retreating to 3 m
          distance: 1.0          # (f_x <= 0.3) left it untrained: X then followed in 46 of
          retreat: 4.0           # 63 held-out seeds, against 51 with 4 m)
          speed: 0.1
    until: [{converged: {dof: tracking.x, window: 40}}]
    timeout: 1200                # as learn_y (with 560 s, 4 of seeds 0-3071 timed out here)
  - name: follow
    adapt: [tracking.x, tracking.y, tracking.z]   # learning goes on, greedy (as URIS)
    events:                      # ODIN holds its yaw: it follows behind the target along
      - at: 0.0                  # whatever heading it has. Way-points within 1 m of the
        target_motion:           # center (assumption) leave room for the reward band's near
          type: waypoints        # edge (1.95 m) 0.74 m off the wall for any heading; at 1.8 m
          points: [[0.8, 0.6, 1.2], [0.5, -0.8, 1.8], [-0.6, 0.2, 1.4]]   # out, the wall
          # blocked a vehicle that faced it from backing off (X followed in 51/63 seeds, 62/63)
          speed: 0.05
          loop: true
    until: [{duration: 240}]
    expect:                      # as uris_follow's follow_circle: the learned policies
      mean_reward: {tracking: {x: 0.7, y: 0.7, z: 0.7}}   # follow the target
