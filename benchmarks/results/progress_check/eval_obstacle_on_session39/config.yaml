navigation:
  replan_period: 1.0
  scan_timeout: 0.5
  odom_timeout: 0.5
  costmap:
    inflation_radius: 0.55
    cost_scaling: 3.0
  mark_scans: true
  clear_scans: false
  on_no_valid: recover
  movers: 'off'
  tracker:
    map_margin: 0.15
    cluster_gap: 0.2
    min_points: 2
    max_extent: 1.2
    gate: 0.8
    accel_std: 2.0
    position_std: 0.05
    max_age: 0.6
    min_hits: 3
  progress_timeout: 10.0
  progress_radius: 0.5
  backup_distance: 0.0
  backup_speed: 0.025
dwa:
  n_v: 7
  n_w: 9
  horizon: 1.7
  rollout_dt: 0.1
  critics:
  - obstacle
  - goal
  - speed
  - path
  - smooth_v
  - smooth_w
  critic_settings: {}
  lookahead: 0.6
  lookahead_time: 0.6
  safety_margin: 0.02
  clearance_cap: 1.0
  path_window: 2.0
  goal_tolerance: 0.15
  recovery_gain: 1.5
