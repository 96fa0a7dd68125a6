"""Pictures of results: charts, offscreen rendering, videos and snapshots, the report and the replay."""
