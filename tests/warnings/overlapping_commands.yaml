# operator commands whose windows overlap: only the first listed acts while both would
# warn: 13:7: world.teleoperation.1: overlaps the command of world.teleoperation.0 from 12 s to 13 s: there only the first listed acts (commands do not combine; split them, or give one command both DOFs)
# warn: 31:22: tasks.0.events.1.teleoperate: overlaps the command of tasks.0.events.0.teleoperate from 2 s to 4 s: there only the first listed acts (commands do not combine; split them, or give one command both DOFs)
name: overlapping_commands
vehicle: uris
world:
  tank: {shape: cylinder, diameter: 4.5, depth: 1.2}
  hold_depth: 0.6
  vehicle: {position: [-1.2, 0.0, 0.6]}
  target: {position: [0.4, 0.0, 0.6]}
  teleoperation:                 # on the mission's clock
    - {at: 10.0, duration: 5.0, action: {x: 0.2}}
    - {at: 12.0, duration: 1.0, action: {yaw: 0.2}}
behaviors:
  operator: {type: teleoperation}
  target_following:
    type: sonql
    dofs:
      yaw:
        state: [f_y, df_y]
        reward:
          regions: [{variable: f_y, interval: [-0.2, 0.2], reward: 1}]
        sonql: {alpha: 0.1, gamma: 0.9, epsilon: 0.3}
priority: [operator, target_following]
tasks:
  - name: learn_yaw
    learn: [target_following.yaw]
    until: [{converged: target_following.yaw}]
    events:
      - teleoperate: {at: 0.0, duration: 4.0, action: {yaw: 0.8}}
      - teleoperate: {at: 2.0, duration: 4.0, action: {x: 0.5}}
      - teleoperate: {at: 6.0, duration: 1.0, action: {x: 0.5}}
