# The simulation's state.

uint8 STATE_STOPPED = 0        # paused at the initial state (stopping resets)
uint8 STATE_PLAYING = 1
uint8 STATE_PAUSED = 2
uint8 STATE_QUITTING = 3
uint8 STATE_NO_WORLD = 4
uint8 STATE_LOADING_WORLD = 5

uint8 state
