# ppo preset `fast`: PPO fine-tuning of a `fast` BC model with the three robots of its data, under the `realistic` profile (latency, motor lag, wheel and odometry errors, each robot's lidar); otherwise `quick`.
# Fields of navlearn.train.ppo.PPOConfig that differ from its defaults.
robots: [turtlebot3_burger, jackal, jackal_fast]
realism: realistic
