// sim/script/actions.inc — the actions the script world offers (descriptor list).
// The ABI lists actions statically, so this names every perception.* and motion.*
// action of config/models/table_assembly.yaml; the cell routes them here.
inline constexpr const char* kScriptActions[] = {
    "perception.track_hands",     "perception.estimate_tabletop", "perception.count_legs",
    "perception.watch_leg_pickup", "perception.locate_leg",       "perception.verify_leg",
    "perception.estimate_leg_poses", "motion.hold_tabletop",      "motion.release_tabletop",
    "motion.pass_leg",            nullptr,
};
