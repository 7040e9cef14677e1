# The paper's obstacle scenario: a cluttered room-and-corridor map (navlearn's obstacle_rich
# family, seed 100), an A* route of about 8 m along the top corridor, and unmapped obstacles
# (only the lidar sees them) on and beside that route.
name: obstacle
map: office_cluttered
start: [4.525, 7.575, 0.5404]
goal: [11.475, 7.425]
time_limit: 120.0
robot: turtlebot3_burger
obstacles:
- circle: [6.55, 8.72, 0.15]
- circle: [7.575, 8.3644, 0.1886]
- circle: [8.9, 8.78, 0.12]
