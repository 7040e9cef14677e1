# bc preset `crowd`: The learned DWA among people (issue 14): the `motion` observation (the default critic table plus the dynamic critic and, per candidate, the predicted closest approach to the movers and its time; 700 values), 2 to 16 walkers per episode seen through the lidar tracker; otherwise `quick`.
# Fields of navlearn.train.bc.BCConfig that differ from its defaults.
data:
  dwa:
    critics: [obstacle, goal, speed, path, smooth_v, smooth_w, dynamic, mover_distance, mover_time]
  walkers: [2, 16]
  movers: lidar
