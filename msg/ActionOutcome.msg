# What an action did: one per goal, whatever its terminal state.
ErrorCodes code
string message
string status                 # succeeded | failed | aborted | preempted
string object                 # the object picked or placed
string object_type
string box
string grasp                  # the grasp location chosen
string slot
string location               # go_to: the location reached
float64 planning_time         # s, all its skills
float64 expected_duration     # s the robot was planned to move
float64 execution_time        # s from the goal's start to its outcome
float64 path_length           # rad, joint space, executed motions
float64 cost
string[] skills               # the skills run, in order
string holding                # what the gripper holds now the action ended ('' : nothing)
string retreat                # the arm was left in contact at this location: the next action first leaves along its leave line ('' : free)
