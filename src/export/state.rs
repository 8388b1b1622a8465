//! The per-frame state table (`state.csv`): one row per frame, fixed decimal formatting so equal states
//! give equal bytes.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::error::Error;
use crate::eye::resources::FrameState;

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

/// Buckets of the plot envelope: about two per plot column (`plot::PLOT_SIZE` is 1200 wide).
pub const PLOT_BUCKETS: usize = 2048;

/// The plotted series of a run (pupil, mean pupil, upper lid, lower lid, defocus), kept as a min/max
/// envelope over at most [`PLOT_BUCKETS`] time buckets, so its memory does not grow with the frame count.
/// With no more frames than buckets every frame has its own bucket and the plot shows every state.
#[derive(Clone, Debug)]
pub struct PlotEnvelope {
    start: u64,
    frames: u64,
    buckets: Vec<Bucket>,
}

/// One time bucket: its time span (s), and per series the smallest and largest value.
#[derive(Clone, Copy, Debug)]
pub struct Bucket {
    /// First and last time in the bucket, s.
    pub time_s: (f64, f64),
    /// Smallest value of each series.
    pub lo: [f64; 5],
    /// Largest value of each series.
    pub hi: [f64; 5],
    /// States in the bucket.
    pub count: u32,
}

impl PlotEnvelope {
    /// An empty envelope for frames `start..end`.
    pub fn new(start: u64, end: u64) -> Self {
        let frames = end.saturating_sub(start).max(1);
        let empty = Bucket {
            time_s: (0.0, 0.0),
            lo: [f64::INFINITY; 5],
            hi: [f64::NEG_INFINITY; 5],
            count: 0,
        };
        Self {
            start,
            frames,
            buckets: vec![empty; (frames as usize).min(PLOT_BUCKETS)],
        }
    }

    /// The envelope of a list of states (frames numbered from the first).
    pub fn from_states(states: &[FrameState]) -> Self {
        let start = states.first().map_or(0, |s| s.frame);
        let mut e = Self::new(start, start + states.len() as u64);
        for s in states {
            e.push(s);
        }
        e
    }

    /// Adds the state of one frame.
    pub fn push(&mut self, s: &FrameState) {
        let n = self.buckets.len() as u64;
        let i = (s.frame.saturating_sub(self.start) * n / self.frames).min(n - 1) as usize;
        let b = &mut self.buckets[i];
        let values = [
            s.pupil_mm,
            s.pupil_mean_mm,
            s.upper_lid_mm,
            s.lower_lid_mm,
            s.defocus_d,
        ];
        if b.count == 0 {
            b.time_s.0 = s.time_s;
        }
        b.time_s.1 = s.time_s;
        for (k, v) in values.into_iter().enumerate() {
            if v.is_finite() {
                b.lo[k] = b.lo[k].min(v);
                b.hi[k] = b.hi[k].max(v);
            }
        }
        b.count += 1;
    }

    /// Whether no state was added.
    pub fn is_empty(&self) -> bool {
        self.buckets.iter().all(|b| b.count == 0)
    }

    /// The time of the last state, s.
    pub fn end_time_s(&self) -> f64 {
        self.buckets
            .iter()
            .rev()
            .find(|b| b.count > 0)
            .map_or(0.0, |b| b.time_s.1)
    }

    /// The polyline of series `k` (time s, value): one point per single-state bucket, the bucket's
    /// minimum and maximum at its mid time otherwise.
    pub fn line(&self, k: usize) -> Vec<(f64, f64)> {
        let mut points = Vec::with_capacity(2 * self.buckets.len());
        for b in self
            .buckets
            .iter()
            .filter(|b| b.count > 0 && b.lo[k] <= b.hi[k])
        {
            if b.count == 1 || b.lo[k] == b.hi[k] {
                points.push((b.time_s.0, b.lo[k]));
            } else {
                let t = 0.5 * (b.time_s.0 + b.time_s.1);
                points.push((t, b.lo[k]));
                points.push((t, b.hi[k]));
            }
        }
        points
    }
}

/// `state.csv` written as a run goes: rows stream into a temporary sibling that is fsynced and renamed
/// over `state.csv` by [`StateLog::finish`] (an interrupted run leaves no partial `state.csv`), and the
/// plot keeps its bounded [`PlotEnvelope`]. Memory stays flat however many frames run.
pub struct StateLog {
    path: PathBuf,
    tmp: PathBuf,
    csv: Option<std::io::BufWriter<std::fs::File>>,
    row: String,
    /// The plotted series so far.
    pub envelope: PlotEnvelope,
    /// Rows written so far.
    pub rows: u64,
}

impl StateLog {
    /// Starts `path` (its temporary sibling is created now) for frames `start..end`.
    pub fn create(path: &Path, start: u64, end: u64) -> Result<Self, Error> {
        let tmp = crate::io::atomic::temp_path(path);
        let file = std::fs::File::create(&tmp).map_err(|source| Error::Write {
            path: path.to_path_buf(),
            source,
        })?;
        let mut log = Self {
            path: path.to_path_buf(),
            tmp,
            csv: Some(std::io::BufWriter::new(file)),
            row: String::with_capacity(256),
            envelope: PlotEnvelope::new(start, end),
            rows: 0,
        };
        log.row.push_str(CSV_HEADER);
        log.row.push('\n');
        log.write_row()?;
        Ok(log)
    }

    fn write_row(&mut self) -> Result<(), Error> {
        use std::io::Write as _;
        let result = match self.csv.as_mut() {
            Some(csv) => csv.write_all(self.row.as_bytes()),
            None => Ok(()),
        };
        self.row.clear();
        result.map_err(|source| self.fail(source))
    }

    fn fail(&self, source: std::io::Error) -> Error {
        let _ = std::fs::remove_file(&self.tmp);
        Error::Write {
            path: self.path.clone(),
            source,
        }
    }

    /// Appends the state of one frame.
    pub fn push(&mut self, s: &FrameState) -> Result<(), Error> {
        write_csv_row(&mut self.row, s);
        self.envelope.push(s);
        self.rows += 1;
        self.write_row()
    }

    /// Flushes, fsyncs and renames the table into place; returns the plot envelope and the row count.
    pub fn finish(mut self) -> Result<(PlotEnvelope, u64), Error> {
        let Some(csv) = self.csv.take() else {
            return Ok((self.envelope.clone(), self.rows));
        };
        let result = csv
            .into_inner()
            .map_err(|e| e.into_error())
            .and_then(|f| f.sync_all())
            .and_then(|()| std::fs::rename(&self.tmp, &self.path));
        result.map_err(|source| self.fail(source))?;
        Ok((self.envelope.clone(), self.rows))
    }
}

impl Drop for StateLog {
    /// A log dropped before [`StateLog::finish`] (a failed run) removes its temporary file.
    fn drop(&mut self) {
        if self.csv.take().is_some() {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn state(frame: u64, pupil_mm: f64) -> FrameState {
        FrameState {
            frame,
            time_s: frame as f64 / 24.0,
            pupil_mm,
            ..FrameState::default()
        }
    }

    #[test]
    fn few_frames_plot_every_state_and_many_keep_their_extremes() {
        let few: Vec<FrameState> = (0..100).map(|f| state(f, 3.0 + f as f64 * 0.01)).collect();
        let line = PlotEnvelope::from_states(&few).line(0);
        assert_eq!(line.len(), 100);
        for (p, s) in line.iter().zip(&few) {
            assert_eq!(*p, (s.time_s, s.pupil_mm));
        }
        // 100 000 frames with one-frame spikes: the envelope is bounded and keeps each spike.
        let mut e = PlotEnvelope::new(0, 100_000);
        for f in 0..100_000 {
            let v = if f % 9973 == 0 { 8.0 } else { 4.0 };
            e.push(&state(f, v));
        }
        let line = e.line(0);
        assert!(line.len() <= 2 * PLOT_BUCKETS);
        let spikes = line.iter().filter(|p| p.1 == 8.0).count();
        assert_eq!(spikes, 100_000usize.div_ceil(9973));
        assert!(line.iter().all(|p| p.1 == 4.0 || p.1 == 8.0));
    }
}
