//! Recorded sessions: every input that changed the world, as JSON lines, each with the world
//! (generation, step) it was applied before and the wall time. The sim thread hands entries
//! to a writer thread through an unbounded channel, so recording never blocks a step; the
//! file is flushed whenever the channel runs dry. `load` reads a recording back for
//! `pourlab replay`. Owns the file format; the sim thread decides what to record and replays it.
//!
//! An existing file is never overwritten: `start` renames it aside first (`NAME.<unix-seconds>`).
//!
//! The first line is `start` (the scene, the settings a replay must share and the model
//! version, generation 0); the last, written at shutdown, is `end`. A replay of a recording
//! made by another model version warns and says what changed in between.
//! A replay applies each entry when its (gen, step) comes round, so it repeats the world step
//! for step (numbers are written and read back exactly: serde_json's `float_roundtrip`).

use std::io::{BufRead, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::mpsc::{Receiver, Sender, channel};
use std::thread::JoinHandle;
use std::time::Instant;

use anyhow::{Context, bail};
use glam::{DQuat, DVec3};
use liquid::Pose;
use serde::{Deserialize, Serialize};

use crate::scene_json::SceneJson;

/// The version of the model's behaviour, written in every recording's `start` line. Bump it
/// when the world's behaviour changes for the same inputs; regenerate tests/fixtures with
/// `POURLAB_REGENERATE_FIXTURE=1` and say why, in a new line of `MODEL_CHANGES`.
pub const MODEL_VERSION: u32 = 5;

/// What each model version changed, oldest first: a replay of another version prints the
/// changes between the two.
pub const MODEL_CHANGES: &[(u32, &str)] = &[
    (
        1,
        "the first versioned model (recordings without a version are this one)",
    ),
    (
        2,
        "hard cases (issue 12): controller and API poses glide over one input interval and a \
         move beyond the scene's teleport speed hands the liquid no speed, and a drop runs off \
         a level face no faster than it landed; at the particle \
         bound liquid waits in its container, and the outflow carry is in flight, not in the \
         container; a dipped container fills to the outside level under its trapped air; a \
         path on a face's plane counts as outside; the level budget is relative to the \
         container; the thesis scene pours by the instant law",
    ),
    (
        3,
        "a container let go of tilted (a release, or a grab that lapsed) settles upright at \
         180°/s along a path, where it was let go of and keeping its heading (issue 15); the \
         exact level kernel for any face count (levels move in their last bits) and particles \
         tested only at their events, in falling index order (issue 13)",
    ),
    (
        4,
        "colour and motion (issue 14): surfaces slosh, a container's surface normal swinging \
         with its motion as a damped oscillator at its first sloshing mode, and the level, F, \
         V_m and outflow follow the swung plane; a gas-tight container whose liquid covers its \
         mouth pours only as bubbles the size of its opening enter; liquid has species that mix \
         by volume; /api/state adds surface_normal, contents, species ledgers and \
         report.bubbles",
    ),
    (
        5,
        "a source's emission jitter draws its normals by the ziggurat instead of Box-Muller \
         (issue 13): the same normal distribution, another random stream, so a tap's particles \
         fall on other paths; the exact kernel sums a mesh's faces in runs of 64 at once where \
         a level lies wholly above or below a run (levels, V_m and section areas move in their \
         last bits)",
    ),
];

/// Recordings made before the version was written are version 1.
fn unversioned() -> u32 {
    1
}

/// What differs between a recording's model version and this server's (`None`: the same).
pub fn model_version_difference(recorded: u32) -> Option<String> {
    version_difference(recorded, MODEL_VERSION, MODEL_CHANGES)
}

fn version_difference(recorded: u32, current: u32, changes: &[(u32, &str)]) -> Option<String> {
    if recorded == current {
        return None;
    }
    let (older, newer) = (recorded.min(current), recorded.max(current));
    let mut between: Vec<String> = changes
        .iter()
        .filter(|&&(v, _)| v > older && v <= newer)
        .map(|(v, what)| format!("version {v}: {what}"))
        .collect();
    let known = changes.iter().map(|&(v, _)| v).max().unwrap_or(0);
    if newer > known {
        between.push(format!("after version {known}: not known to this server"));
    }
    let what = between.join("; ");
    Some(format!(
        "the recording was made by model version {recorded} and this server runs version \
         {current}, so the replay may differ from the session; what changed in between: {what}"
    ))
}

/// One line of a recording.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Entry {
    /// The scene generation the input was applied in (0 for the starting scene).
    pub generation: u64,
    /// The world's step count when it was applied: it acts from step `step + 1`.
    pub step: u64,
    /// Milliseconds since recording started (informative; replays go by steps).
    pub ms: f64,
    pub input: Input,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Input {
    /// The first line: the starting scene, the tracker smoothing in use and the model version.
    Start {
        scene: Box<SceneJson>,
        smoothing_s: f64,
        #[serde(default = "unversioned")]
        model_version: u32,
    },
    /// A new world: `PUT /api/scene` or a reset. Stamped where the world was swapped in (a
    /// live one is built off the sim thread while the old world steps on), which is where a
    /// replay builds and swaps it in.
    Scene(Box<SceneJson>),
    /// A pose from the API (`by: "api"`) or a controller (`by: "ws:SLOT"`).
    Pose {
        container: String,
        pose: PoseRec,
        by: String,
    },
    Path {
        container: String,
        keys: Vec<(f64, PoseRec)>,
    },
    ClearPath {
        container: String,
    },
    /// A tap's state after the change.
    Source {
        source: String,
        on: bool,
        rate_ml_per_s: f64,
        /// The species it pours from now on, when the change named one.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        species: Option<String>,
    },
    /// Who holds a container now (`null`: nobody).
    Hold {
        container: String,
        slot: Option<u16>,
    },
    /// A tracker sample: the receiver's pose in the source frame and the calibrated target.
    Tracker {
        container: String,
        station: u8,
        raw: PoseRec,
        target: PoseRec,
    },
    /// The tracker stopped: the container stays where it is.
    TrackerLost {
        container: String,
    },
    /// The recording ends here (the server stopped).
    End,
}

/// A pose as numbers: position (m) and quaternion `[x, y, z, w]`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PoseRec {
    pub position: [f64; 3],
    pub orientation: [f64; 4],
}

impl From<Pose> for PoseRec {
    fn from(p: Pose) -> PoseRec {
        PoseRec {
            position: p.position.to_array(),
            orientation: p.orientation.to_array(),
        }
    }
}

impl PoseRec {
    pub fn to_pose(self) -> Pose {
        Pose::new(
            DVec3::from_array(self.position),
            DQuat::from_array(self.orientation),
        )
    }
}

/// The sim thread's end: stamps and queues entries.
pub struct Recorder {
    tx: Sender<Entry>,
    start: Instant,
}

impl Recorder {
    pub fn record(&self, generation: u64, step: u64, input: Input) {
        let entry = Entry {
            generation,
            step,
            ms: self.start.elapsed().as_secs_f64() * 1e3,
            input,
        };
        // The writer only goes away after a write error, which it has logged already.
        let _ = self.tx.send(entry);
    }
}

/// The writer thread; `finish` waits for it once the `Recorder` is dropped.
pub struct RecorderThread(JoinHandle<()>);

impl RecorderThread {
    pub fn finish(self) {
        if self.0.join().is_err() {
            tracing::error!("the recording thread panicked");
        }
    }
}

/// Most a recording grows to: a tracker sample's line is about 300 bytes, so this is more
/// than a day of a 120 Hz tracker. Past it inputs are no longer recorded and the server says
/// so once, so that no client can fill the disk through it; a replay of a recording cut there
/// plays to the cut and runs on.
pub const MAX_RECORDING_BYTES: u64 = 4 << 30;

/// Creates `path` and starts writing to it. An existing file (say, the session of a server
/// that crashed and was restarted) is first renamed aside to `NAME.<unix-seconds>` (or
/// `NAME.<unix-seconds>.N` if that is taken), and the rename is logged: nothing is lost.
pub fn start(path: &Path) -> anyhow::Result<(Recorder, RecorderThread)> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("cannot create the directory {}", dir.display()))?;
    }
    if let Some(aside) = move_aside(path)? {
        tracing::warn!(
            file = %path.display(),
            kept = %aside.display(),
            "a recording already existed: renamed aside"
        );
    }
    let file = std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(path)
        .with_context(|| format!("cannot create the recording {}", path.display()))?;
    let (tx, rx) = channel();
    let shown = path.display().to_string();
    let thread = std::thread::Builder::new()
        .name("record".into())
        .spawn(move || {
            if let Err(e) = write(&rx, BufWriter::new(file), MAX_RECORDING_BYTES) {
                tracing::error!(file = %shown, "recording stopped: {e}");
            }
        })
        .context("starting the recording thread")?;
    Ok((
        Recorder {
            tx,
            start: Instant::now(),
        },
        RecorderThread(thread),
    ))
}

/// Renames an existing `path` to a free `NAME.<unix-seconds>[.N]`; `None` if there was none.
fn move_aside(path: &Path) -> anyhow::Result<Option<PathBuf>> {
    match std::fs::symlink_metadata(path) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => bail!("cannot look at the recording {}: {e}", path.display()),
        Ok(m) if m.is_dir() => bail!(
            "cannot create the recording {}: it is a directory",
            path.display()
        ),
        Ok(_) => {}
    }
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let with = |suffix: String| {
        let mut name = path.as_os_str().to_owned();
        name.push(suffix);
        PathBuf::from(name)
    };
    let aside = std::iter::once(with(format!(".{secs}")))
        .chain((1..1000).map(|n| with(format!(".{secs}.{n}"))))
        .find(|p| matches!(std::fs::symlink_metadata(p), Err(e) if e.kind() == std::io::ErrorKind::NotFound))
        .with_context(|| format!("no free name to keep the old recording {}", path.display()))?;
    std::fs::rename(path, &aside).with_context(|| {
        format!(
            "cannot rename the old recording {} to {}",
            path.display(),
            aside.display()
        )
    })?;
    Ok(Some(aside))
}

fn write(rx: &Receiver<Entry>, mut out: impl Write, limit_bytes: u64) -> std::io::Result<()> {
    let mut written = 0u64;
    let mut full = false;
    while let Ok(first) = rx.recv() {
        for entry in std::iter::once(first).chain(rx.try_iter()) {
            // Past the limit the channel is still drained, so nothing piles up in memory.
            if full {
                continue;
            }
            let line = serde_json::to_vec(&entry)?;
            if written + line.len() as u64 + 1 > limit_bytes {
                full = true;
                tracing::error!(
                    limit_bytes,
                    "the recording reached its size limit: later inputs are not recorded"
                );
                continue;
            }
            out.write_all(&line)?;
            out.write_all(b"\n")?;
            written += line.len() as u64 + 1;
        }
        out.flush()?;
    }
    out.flush()
}

/// A recording read back: its start and the entries after it.
#[derive(Clone, Debug)]
pub struct Recording {
    pub scene: SceneJson,
    pub smoothing_s: f64,
    pub model_version: u32,
    pub entries: Vec<Entry>,
}

/// Reads a recording; errors name the line.
pub fn load(path: &Path) -> anyhow::Result<Recording> {
    let file = std::fs::File::open(path)
        .with_context(|| format!("cannot open the recording {}", path.display()))?;
    let mut entries = Vec::new();
    for (n, line) in std::io::BufReader::new(file).lines().enumerate() {
        let line = line.with_context(|| format!("{}: line {}", path.display(), n + 1))?;
        if line.trim().is_empty() {
            continue;
        }
        let entry: Entry = crate::json::from_json(line.as_bytes())
            .map_err(|e| anyhow::anyhow!("{}: line {}: {e}", path.display(), n + 1))?;
        entries.push(entry);
    }
    let mut entries = entries.into_iter();
    let (scene, smoothing_s, model_version) = match entries.next() {
        Some(Entry {
            generation: 0,
            input:
                Input::Start {
                    scene,
                    smoothing_s,
                    model_version,
                },
            ..
        }) if smoothing_s.is_finite() && smoothing_s >= 0.0 => (*scene, smoothing_s, model_version),
        _ => bail!(
            "{}: a recording starts with its `start` line (generation 0)",
            path.display()
        ),
    };
    let entries: Vec<Entry> = entries.collect();
    if let Some(w) = entries
        .windows(2)
        .position(|w| (w[1].generation, w[1].step) < (w[0].generation, w[0].step))
    {
        bail!(
            "{}: line {}: entries must not go back in (generation, step)",
            path.display(),
            w + 3
        );
    }
    Ok(Recording {
        scene,
        smoothing_s,
        model_version,
        entries,
    })
}

#[cfg(test)]
mod tests {

    #[test]
    fn a_recording_stops_at_its_size_limit_and_keeps_draining() {
        let (tx, rx) = channel();
        let entry = |step| Entry {
            generation: 1,
            step,
            ms: 0.0,
            input: Input::ClearPath {
                container: "cup".into(),
            },
        };
        let line = serde_json::to_vec(&entry(0)).unwrap().len() as u64 + 1;
        for step in 0..100 {
            tx.send(entry(step)).unwrap();
        }
        drop(tx);
        let mut out = Vec::new();
        write(&rx, &mut out, 10 * line).unwrap();
        let text = String::from_utf8(out).unwrap();
        assert_eq!(text.lines().count(), 10, "{text}");
        assert!(rx.try_recv().is_err(), "the channel was drained");
    }

    use super::*;
    use pourlab_e2e::temp::TempDir;

    #[test]
    fn entries_round_trip_exactly_and_bad_files_name_the_line() {
        let dir = TempDir::new("record");
        let path = dir.file("session.jsonl");
        let (scene, _) = crate::scenes::load("thesis").unwrap();
        let awkward = Pose::new(
            DVec3::new(0.1 + 0.2, 1.0 / 3.0, -2.0f64.sqrt()),
            DQuat::from_rotation_x(0.7),
        );
        let (rec, thread) = start(&path).unwrap();
        rec.record(
            0,
            0,
            Input::Start {
                scene: Box::new(scene.clone()),
                smoothing_s: 0.04,
                model_version: MODEL_VERSION,
            },
        );
        rec.record(
            1,
            17,
            Input::Pose {
                container: "cup".into(),
                pose: awkward.into(),
                by: "api".into(),
            },
        );
        rec.record(1, 20, Input::End);
        drop(rec);
        thread.finish();
        let back = load(&path).unwrap();
        assert_eq!(back.model_version, MODEL_VERSION);
        assert_eq!(back.entries.len(), 2);
        let Input::Pose { pose, .. } = &back.entries[0].input else {
            panic!("{:?}", back.entries[0])
        };
        assert_eq!(pose.to_pose(), awkward, "bit for bit");
        assert_eq!(back.entries[1].input, Input::End);

        std::fs::write(
            &path,
            "{\"generation\": 0, \"step\": 0, \"ms\": 0, \"input\": \"end\"}\n",
        )
        .unwrap();
        assert!(
            load(&path)
                .unwrap_err()
                .to_string()
                .contains("starts with its `start`")
        );
        std::fs::write(&path, "not json\n").unwrap();
        assert!(load(&path).unwrap_err().to_string().contains("line 1"));
    }

    #[test]
    fn an_existing_recording_is_renamed_aside_not_truncated() {
        let temp = TempDir::new("record-aside");
        let dir = temp.path();
        let path = dir.join("session.jsonl");
        let crashed = "{\"the\": \"crashed session\"}\n";
        let older = "{\"an\": \"older one\"}\n";
        let kept = |dir: &Path| {
            let mut v: Vec<String> = std::fs::read_dir(dir)
                .unwrap()
                .map(|e| std::fs::read_to_string(e.unwrap().path()).unwrap())
                .collect();
            v.sort();
            v
        };
        // Twice within the same second: the second rename must not overwrite the first.
        for (n, old) in [crashed, older].iter().enumerate() {
            std::fs::write(&path, old).unwrap();
            let (rec, thread) = start(&path).unwrap();
            rec.record(1, 5, Input::End);
            drop(rec);
            thread.finish();
            let files = kept(dir);
            assert_eq!(files.len(), n + 2, "{files:?}");
        }
        let fresh = std::fs::read_to_string(&path).unwrap();
        assert!(
            fresh.contains("\"end\"") && fresh.lines().count() == 1,
            "{fresh}"
        );
        let files = kept(dir);
        assert!(files.contains(&crashed.to_string()), "{files:?}");
        assert!(files.contains(&older.to_string()), "{files:?}");
        let names: Vec<_> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .collect();
        assert!(
            names.iter().all(|n| n.starts_with("session.jsonl")),
            "{names:?}"
        );
        // A directory is not a recording to keep: refused, left alone.
        let sub = dir.join("sub");
        std::fs::create_dir(&sub).unwrap();
        let e = start(&sub).err().unwrap().to_string();
        assert!(e.contains("is a directory"), "{e}");
        assert!(sub.is_dir());
    }

    #[test]
    fn a_recording_without_a_model_version_is_version_one() {
        let dir = TempDir::new("unversioned");
        let path = dir.file("session.jsonl");
        let (scene, _) = crate::scenes::load("thesis").unwrap();
        let mut start = serde_json::to_value(Entry {
            generation: 0,
            step: 0,
            ms: 0.0,
            input: Input::Start {
                scene: Box::new(scene),
                smoothing_s: 0.04,
                model_version: MODEL_VERSION,
            },
        })
        .unwrap();
        start["input"]["start"]
            .as_object_mut()
            .unwrap()
            .remove("model_version")
            .unwrap();
        std::fs::write(&path, format!("{start}\n")).unwrap();
        let back = load(&path).unwrap();
        assert_eq!(back.model_version, 1);
        // This server is version 2: such a replay warns with what changed since.
        let warning = model_version_difference(1).expect("version 1 is not this server's");
        assert!(warning.contains("version 2: hard cases"), "{warning}");
        assert_eq!(model_version_difference(MODEL_VERSION), None);
    }

    #[test]
    fn another_model_version_says_what_changed_in_between() {
        let changes = [
            (1, "first"),
            (2, "wetter walls"),
            (3, "faster glugs"),
            (4, "later"),
        ];
        let older = version_difference(1, 3, &changes).unwrap();
        assert!(
            older.contains("version 1 and this server runs version 3"),
            "{older}"
        );
        assert!(
            older.contains("version 2: wetter walls; version 3: faster glugs"),
            "{older}"
        );
        assert!(
            !older.contains("first") && !older.contains("later"),
            "{older}"
        );
        let newer = version_difference(4, 3, &changes).unwrap();
        assert!(newer.contains("version 4: later"), "{newer}");
        let unknown = version_difference(9, 3, &changes).unwrap();
        assert!(
            unknown.contains("version 4: later; after version 4: not known to this server"),
            "{unknown}"
        );
        assert_eq!(version_difference(3, 3, &changes), None);
        let past_the_list = version_difference(2, 1, &[(1, "first")]).unwrap();
        assert!(
            past_the_list.contains("not known to this server"),
            "{past_the_list}"
        );
    }
}
