frontend: {tracker: {klt_window: 100001}}
msckf: [1, 2]
