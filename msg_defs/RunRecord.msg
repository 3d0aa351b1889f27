# crazyflie_sil/msg/RunRecord: bag-only record of one simulator run.
# Written twice per run, on its own topic: once when the run starts and once when it ends,
# so that a bag carries everything needed to reproduce and judge the run by itself.

# "start" or "end"
string phase
# crazyflie_sil package version that produced the run
string package_version
# firmware generation emulated by the controller, e.g. "2021.06" or "2026.08"
string firmware_variant
# vehicle profile name, e.g. "lab4" or "sysid"
string profile
# flight plan name, e.g. "A" or "B"
string plan
# seed of every random stream in the run
uint32 seed
# full parameters of every component, as YAML
string config_yaml
# outcome (status, flight time, time per waypoint) as YAML; empty at start
string result_yaml
