frontend:
  frame_rate: 30
  frame_rate: 1e9
