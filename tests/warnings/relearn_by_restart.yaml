# a restart runs again the tasks it goes back over: their relearn applies without retries
# (learn_yaw's, find's own; pause's has nothing to relearn); after the task that restarts,
# relearn never applies
# warn: 32:14: tasks.1.relearn: the task learns no DOF ('learn'): nothing to relearn
# warn: 43:14: tasks.3.relearn: the task never runs again (no 'retries', and no 'on_failure' restarts from it or a task before it): it never applies
name: relearn_by_restart
vehicle: uris
world:
  tank: {shape: cylinder, diameter: 4.5, depth: 1.2}
  hold_depth: 0.6
  vehicle: {position: [-1.2, 0.0, 0.6]}
  target: {position: [0.4, 0.0, 0.6]}
behaviors:
  target_following:
    type: sonql
    dofs:
      yaw:
        state: [f_y, df_y]
        reward:
          regions: [{variable: f_y, interval: [-0.2, 0.2], reward: 1}]
        sonql: {alpha: 0.1, gamma: 0.9, epsilon: 0.3}
  target_recovery: {type: recovery, complement_of: target_following}
priority: [target_following, target_recovery]
tasks:
  - name: learn_yaw
    learn: [target_following.yaw]
    until: [{converged: target_following.yaw}]
    timeout: 60
    relearn: true
  - name: pause                  # no timeout, run again by find's restart: learns nothing
    until: [{duration: 1}]
    relearn: true
  - name: find
    learn: [target_following.yaw]
    until: [{target_seen: 3}]
    timeout: 30
    relearn: true
    on_failure: {restart_from: learn_yaw, times: 2}
  - name: again
    learn: [target_following.yaw]
    until: [{converged: target_following.yaw}]
    timeout: 60
    relearn: true
