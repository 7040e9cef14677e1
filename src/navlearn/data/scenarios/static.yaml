# The paper's static scenario: a generated open-family office map (seed 100), no unmapped
# obstacles, an A* route of about 6 m.
name: static
map: office_open
start:
- 5.675
- 8.925
- -0.1974
goal:
- 3.325
- 6.725
time_limit: 120.0
robot: turtlebot3_burger
obstacles: []
