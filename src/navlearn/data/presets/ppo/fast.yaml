# ppo preset `fast`: PPO fine-tuning of a `fast` BC model with the three robots of its data, under the `realistic` profile (latency, motor lag, wheel and odometry errors, each robot's lidar): 200k steps over 8 environments, the checkpoint chosen on 24 validation maps (8 per robot); otherwise `quick`.
# Fields of navlearn.train.ppo.PPOConfig that differ from its defaults.
robots: [turtlebot3_burger, jackal, jackal_fast]
realism: realistic
timesteps: 200000
n_envs: 8
eval_every: 32768
eval_episodes: 24
