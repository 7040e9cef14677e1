# bc preset `fast`: The learned DWA for robots of any speed (issue 14 item 7): the teacher's episodes with the TurtleBot3, BARN's Jackal (0.5 m/s) and the Jackal at its controller's 2.0 m/s, only those that reach the goal, 200 training episodes; otherwise `quick`.
# Fields of navlearn.train.bc.BCConfig that differ from its defaults.
data:
  episodes: {train: 200, val: 30, meta: 30}
  robots: [turtlebot3_burger, jackal, jackal_fast]
  successes_only: true
