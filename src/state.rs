//! The per-frame state table (`state.csv`): one row per frame, fixed decimal formatting so equal states
//! give equal bytes.

use std::fmt::Write as _;

use crate::resources::FrameState;

/// The CSV header, with units in the column names.
pub const CSV_HEADER: &str = "frame,time_s,pupil_mm,pupil_mean_mm,input_cd_m2,adaptation_cd_m2,upper_lid_mm,\
lower_lid_mm,lid_closure,lid_action,defocus_diopters,vitreous_tilt_x_deg,vitreous_tilt_y_deg,vitreous_roll_deg";

/// Appends one CSV row (with newline) for `s` to `out`.
pub fn write_csv_row(out: &mut String, s: &FrameState) {
    let _ = writeln!(
        out,
        "{},{:.6},{:.6},{:.6},{:.6e},{:.6e},{:.6},{:.6},{:.6},{},{:.6},{:.6},{:.6},{:.6}",
        s.frame,
        s.time_s,
        s.pupil_mm,
        s.pupil_mean_mm,
        s.input_cd_m2,
        s.adaptation_cd_m2,
        s.upper_lid_mm,
        s.lower_lid_mm,
        s.closure,
        s.lid_action,
        s.defocus_d,
        s.vitreous_deg[0],
        s.vitreous_deg[1],
        s.vitreous_deg[2],
    );
}

/// The whole table for a list of states.
pub fn to_csv(states: &[FrameState]) -> String {
    let mut out = String::with_capacity(160 * (states.len() + 1));
    out.push_str(CSV_HEADER);
    out.push('\n');
    for s in states {
        write_csv_row(&mut out, s);
    }
    out
}
