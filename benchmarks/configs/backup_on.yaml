navigation:
  backup_distance: 0.15
