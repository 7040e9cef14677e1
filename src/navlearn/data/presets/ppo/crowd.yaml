# ppo preset `crowd`: PPO fine-tuning of a `crowd` BC model among 2 to 16 walkers seen through the lidar tracker, collisions with people and personal-space intrusion penalised; otherwise `quick`.
# Fields of navlearn.train.ppo.PPOConfig that differ from its defaults.
dwa:
  critics: [obstacle, goal, speed, path, smooth_v, smooth_w, dynamic, mover_distance, mover_time]
walkers: [2, 16]
movers: lidar
reward:
  mover_collision: 50.0
  intrusion: 1.0
