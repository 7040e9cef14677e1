# dataset preset `mix`: The `real` distribution with half of the maps the paper's 12 x 9.6 m clean ones (issue 15).
# Fields of navlearn.planning.neural.dataset.DatasetConfig that differ from its defaults.
episodes: {train: 4000, val: 200, test: 200}
episodes_per_map: 6
max_length_m: 60.0
families: [open, obstacle_rich, warehouse, office, hall, house]
map_size_range_m: [5.0, 60.0]
resolution_range: [0.02, 0.1]
slam_range: [0.0, 1.0]
classic_fraction: 0.5
