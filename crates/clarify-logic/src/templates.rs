//! The four task-template families (single-goal, multi-goal, sequential, partial-order) over
//! abstract proposition slots, and seeded random sampling from them.
