# The outcome of a simulation_interfaces call.

uint8 RESULT_FEATURE_UNSUPPORTED = 0  # the simulator does not have it (GetSimulatorFeatures)
uint8 RESULT_OK = 1
uint8 RESULT_NOT_FOUND = 2            # no match for the input
uint8 RESULT_INCORRECT_STATE = 3      # not in a state where the call can be served
uint8 RESULT_OPERATION_FAILED = 4     # supported, but it failed

uint8 result
string error_message                  # why, for a person
