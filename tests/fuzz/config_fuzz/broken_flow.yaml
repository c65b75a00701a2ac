data_dir: [1, 2
socket: {path: 7}
