//! The calibration: how a receiver's pose in the tracker's source frame becomes a container's
//! pose in the world, its JSON form (validated), the "this is upright, here" capture, and its
//! file (written atomically) behind a [`CalibrationStore`]. Pure maths plus one file; knows
//! nothing of the driver or the sim.

use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, RwLock};

use glam::{DMat3, DQuat, DVec3};
use liquid::Pose;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// A receiver axis, in the receiver's own frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
pub enum Axis {
    #[serde(rename = "x")]
    PlusX,
    #[serde(rename = "-x")]
    MinusX,
    #[serde(rename = "y")]
    PlusY,
    #[serde(rename = "-y")]
    MinusY,
    #[serde(rename = "z")]
    PlusZ,
    #[serde(rename = "-z")]
    MinusZ,
}

impl Axis {
    fn vector(self) -> DVec3 {
        match self {
            Axis::PlusX => DVec3::X,
            Axis::MinusX => DVec3::NEG_X,
            Axis::PlusY => DVec3::Y,
            Axis::MinusY => DVec3::NEG_Y,
            Axis::PlusZ => DVec3::Z,
            Axis::MinusZ => DVec3::NEG_Z,
        }
    }
}

/// `GET`/`PUT /api/tracker/calibration` and the calibration file.
///
/// world position = offset + scale · rotation · source position;
/// world orientation = rotation · receiver orientation · (container +Y → `container_axis`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct CalibrationJson {
    /// Source frame → world, quaternion `[x, y, z, w]` (normalised on input).
    #[schema(min_items = 4, max_items = 4)]
    pub rotation: [f64; 4],
    /// Where the source's origin is in the world (m); each component within ±1000.
    #[schema(min_items = 3, max_items = 3)]
    pub offset: [f64; 3],
    /// World metres per source metre: > 0 and at most 1000.
    pub scale: f64,
    /// The receiver axis that lies along the container's axis (its up when upright):
    /// `x`, `-x`, `y`, `-y`, `z` or `-z`.
    pub container_axis: Axis,
}

/// The largest `scale` accepted: a bench is metres across, and anything far beyond this only
/// sends containers (and their floating-point maths) out of the world.
pub const MAX_SCALE: f64 = 1e3;
/// The largest |`offset`| component accepted (m).
pub const MAX_OFFSET_M: f64 = 1e3;

/// A checked calibration, ready to apply.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Calibration {
    rotation: DQuat,
    offset: DVec3,
    scale: f64,
    axis: Axis,
    /// Takes the container's +Y to the receiver's `axis`.
    axis_rotation: DQuat,
}

/// A receiver's pose as the tracker reports it: metres and a unit quaternion in the source
/// frame (X forward, Y right, Z down).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RawPose {
    pub position: DVec3,
    pub orientation: DQuat,
}

impl RawPose {
    pub fn from_sample(s: &isotrak::codec::Sample) -> RawPose {
        let [w, x, y, z] = s.orientation;
        RawPose {
            position: DVec3::from_array(s.position_m),
            orientation: DQuat::from_xyzw(x, y, z, w),
        }
    }
}

impl Default for Calibration {
    /// The source lying flat with X away from the viewer and Z down (world Y is up, X right,
    /// Z towards the viewer), a receiver whose -Z is the container's axis, and the origin
    /// placed so that the emulator's resting cup lands on the `thesis` cup. Capture to fit a
    /// real bench.
    fn default() -> Calibration {
        let source_to_world = DMat3::from_cols(DVec3::NEG_Z, DVec3::X, DVec3::NEG_Y);
        Calibration::new(
            DQuat::from_mat3(&source_to_world).normalize(),
            DVec3::new(0.25, 0.05, 0.30),
            1.0,
            Axis::MinusZ,
        )
    }
}

impl Calibration {
    /// `rotation` must be a unit quaternion (callers normalise it once: normalising again
    /// would change its last bits, and a saved file would not load back to the same numbers).
    fn new(rotation: DQuat, offset: DVec3, scale: f64, axis: Axis) -> Calibration {
        Calibration {
            rotation,
            offset,
            scale,
            axis,
            axis_rotation: DQuat::from_rotation_arc(DVec3::Y, axis.vector()),
        }
    }

    /// Checks every field; the message names the one at fault.
    pub fn from_json(j: &CalibrationJson) -> Result<Calibration, String> {
        if !j.rotation.iter().all(|v| v.is_finite()) {
            return Err("rotation: every component must be finite".into());
        }
        let q = DQuat::from_array(j.rotation);
        let n = q.length();
        if !(n.is_finite() && n > 1e-6) {
            return Err("rotation: a quaternion of zero length has no direction".into());
        }
        if !j.offset.iter().all(|v| v.is_finite()) {
            return Err("offset: every component must be finite".into());
        }
        if let Some(v) = j.offset.iter().find(|v| v.abs() > MAX_OFFSET_M) {
            return Err(format!(
                "offset: every component must be within ±{MAX_OFFSET_M} m (got {v})"
            ));
        }
        if !(j.scale.is_finite() && j.scale > 0.0 && j.scale <= MAX_SCALE) {
            return Err(format!(
                "scale: must be > 0 and at most {MAX_SCALE} (got {})",
                j.scale
            ));
        }
        let unit = if (n - 1.0).abs() < 1e-12 { q } else { q / n };
        Ok(Calibration::new(
            unit,
            DVec3::from_array(j.offset),
            j.scale,
            j.container_axis,
        ))
    }

    pub fn to_json(&self) -> CalibrationJson {
        CalibrationJson {
            rotation: self.rotation.to_array(),
            offset: self.offset.to_array(),
            scale: self.scale,
            container_axis: self.axis,
        }
    }

    /// The container's pose in the world for a receiver at `raw`.
    pub fn apply(&self, raw: &RawPose) -> Pose {
        Pose::new(
            self.offset + self.scale * (self.rotation * raw.position),
            (self.rotation * raw.orientation * self.axis_rotation).normalize(),
        )
    }

    /// "This is upright, here": tilts the source frame by the least rotation that makes the
    /// container at `raw` upright (its spin about the vertical is kept), then moves the offset
    /// so that it sits at `here`. Scale and axis are kept.
    pub fn capture(&self, raw: &RawPose, here: DVec3) -> Calibration {
        let up_now = self.apply(raw).orientation * DVec3::Y;
        let tilt = DQuat::from_rotation_arc(up_now.normalize(), DVec3::Y);
        let rotation = (tilt * self.rotation).normalize();
        let offset = here - self.scale * (rotation * raw.position);
        Calibration::new(rotation, offset, self.scale, self.axis)
    }

    /// Reads a calibration file; a missing file is the default calibration.
    pub fn load(path: &Path) -> anyhow::Result<Calibration> {
        let bytes = match std::fs::read(path) {
            Ok(b) => b,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                return Ok(Calibration::default());
            }
            Err(e) => anyhow::bail!("calibration file {}: {e}", path.display()),
        };
        let json: CalibrationJson = crate::json::from_json(&bytes)
            .map_err(|e| anyhow::anyhow!("calibration file {}: {e}", path.display()))?;
        Calibration::from_json(&json)
            .map_err(|e| anyhow::anyhow!("calibration file {}: {e}", path.display()))
    }

    /// Writes the file through a temporary file and a rename, so that a crash leaves either
    /// the old calibration or the new one, never half of one.
    pub fn save(&self, path: &Path) -> std::io::Result<()> {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir)?;
        }
        let tmp = with_suffix(path, &format!(".tmp{}", std::process::id()));
        let mut body = serde_json::to_vec_pretty(&self.to_json()).map_err(std::io::Error::other)?;
        body.push(b'\n');
        {
            use std::io::Write;
            let mut f = std::fs::File::create(&tmp)?;
            f.write_all(&body)?;
            f.sync_all()?;
        }
        std::fs::rename(&tmp, path)
    }
}

/// The calibration in use and its file: the file is written first, then memory, one change
/// at a time, so that the two never disagree after a change. Both happen in one blocking task
/// that runs to the end even if the request that asked for it goes away.
pub struct CalibrationStore {
    file: PathBuf,
    shared: Arc<Shared>,
}

struct Shared {
    current: RwLock<Calibration>,
    /// Held across the file write and the swap: installs are never interleaved.
    write: Mutex<()>,
}

impl CalibrationStore {
    /// Loads `file` (the default calibration when it does not exist yet). A file that cannot
    /// be read or is not a calibration is renamed aside (`NAME.bad.<unix-seconds>`) with a
    /// warning and the default is used, so that a bad file cannot stop the server (under a
    /// restart policy, a crash loop). Temporary files that a crash left behind are removed.
    pub fn open(file: PathBuf) -> anyhow::Result<CalibrationStore> {
        remove_stale_temporaries(&file);
        let calibration = Calibration::load(&file).unwrap_or_else(|e| {
            match set_aside(&file) {
                Ok(aside) => tracing::warn!(
                    kept = %aside.display(),
                    "{e}: renamed aside; using the default calibration"
                ),
                Err(why) => tracing::warn!(
                    "{e}: cannot rename it aside ({why}); using the default calibration"
                ),
            }
            Calibration::default()
        });
        let current = RwLock::new(calibration);
        Ok(CalibrationStore {
            file,
            shared: Arc::new(Shared {
                current,
                write: Mutex::new(()),
            }),
        })
    }

    pub fn get(&self) -> Calibration {
        *self
            .shared
            .current
            .read()
            .unwrap_or_else(|p| p.into_inner())
    }

    pub fn file(&self) -> &Path {
        &self.file
    }

    /// Saves `calibration`, then puts it in use, both off the async threads in one task: a
    /// dropped future (a client that hung up) does not stop it half-way.
    pub async fn install(&self, calibration: Calibration) -> std::io::Result<()> {
        let (file, shared) = (self.file.clone(), self.shared.clone());
        tokio::task::spawn_blocking(move || {
            let _one_at_a_time = shared.write.lock().unwrap_or_else(|p| p.into_inner());
            calibration.save(&file)?;
            *shared.current.write().unwrap_or_else(|p| p.into_inner()) = calibration;
            Ok(())
        })
        .await
        .map_err(std::io::Error::other)?
    }
}

/// `path` with `suffix` after its name.
fn with_suffix(path: &Path, suffix: &str) -> PathBuf {
    let mut name = path.as_os_str().to_owned();
    name.push(suffix);
    PathBuf::from(name)
}

/// Renames a bad calibration file to `NAME.bad.<unix-seconds>` (kept for a look).
fn set_aside(path: &Path) -> std::io::Result<PathBuf> {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let aside = with_suffix(path, &format!(".bad.{secs}"));
    std::fs::rename(path, &aside)?;
    Ok(aside)
}

/// Removes `NAME.tmp<pid>` files that [`Calibration::save`] of a process that died mid-write
/// left beside `path` (never this process's own).
fn remove_stale_temporaries(path: &Path) {
    let (Some(dir), Some(name)) = (path.parent(), path.file_name()) else {
        return;
    };
    let dir = if dir.as_os_str().is_empty() {
        Path::new(".")
    } else {
        dir
    };
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    let prefix = format!("{}.tmp", name.to_string_lossy());
    let own = std::process::id().to_string();
    for entry in entries.flatten() {
        let file_name = entry.file_name();
        let Some(pid) = file_name.to_str().and_then(|n| n.strip_prefix(&prefix)) else {
            continue;
        };
        if pid.is_empty() || !pid.bytes().all(|b| b.is_ascii_digit()) || pid == own {
            continue;
        }
        match std::fs::remove_file(entry.path()) {
            Ok(()) => {
                tracing::info!(file = %entry.path().display(), "removed a stale temporary file")
            }
            Err(e) => {
                tracing::warn!(file = %entry.path().display(), "cannot remove a stale temporary file: {e}")
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use pourlab_e2e::temp::TempDir;

    fn raw(position: [f64; 3], orientation: DQuat) -> RawPose {
        RawPose {
            position: DVec3::from_array(position),
            orientation,
        }
    }

    #[test]
    fn the_default_maps_the_emulators_resting_cup_onto_the_thesis_cup_upright() {
        let pose = Calibration::default().apply(&raw([0.30, -0.10, 0.05], DQuat::IDENTITY));
        assert!((pose.position - DVec3::new(0.15, 0.0, 0.0)).length() < 1e-12);
        assert!((pose.orientation * DVec3::Y - DVec3::Y).length() < 1e-12);
        // Lifting the receiver (source Z is down) raises the cup.
        let lifted = Calibration::default().apply(&raw([0.30, -0.10, -0.10], DQuat::IDENTITY));
        assert!((lifted.position.y - 0.15).abs() < 1e-12);
    }

    #[test]
    fn capture_makes_the_current_pose_upright_at_the_target() {
        let tilted = DQuat::from_rotation_x(0.3) * DQuat::from_rotation_y(-0.2);
        let r = raw([0.1, 0.2, -0.3], tilted);
        let here = DVec3::new(0.5, 0.1, -0.2);
        let c = Calibration::default().capture(&r, here);
        let pose = c.apply(&r);
        assert!((pose.position - here).length() < 1e-12);
        assert!((pose.orientation * DVec3::Y - DVec3::Y).length() < 1e-9);
    }

    #[test]
    fn bad_json_is_refused_with_the_field_named() {
        let good = Calibration::default().to_json();
        let cases = [
            (
                CalibrationJson {
                    rotation: [0.0; 4],
                    ..good
                },
                "rotation",
            ),
            (
                CalibrationJson {
                    rotation: [f64::NAN, 0.0, 0.0, 1.0],
                    ..good
                },
                "rotation",
            ),
            (
                CalibrationJson {
                    offset: [0.0, f64::INFINITY, 0.0],
                    ..good
                },
                "offset",
            ),
            (
                CalibrationJson {
                    offset: [0.0, 0.0, -1001.0],
                    ..good
                },
                "offset",
            ),
            (CalibrationJson { scale: 0.0, ..good }, "scale"),
            (
                CalibrationJson {
                    scale: 1e308,
                    ..good
                },
                "scale",
            ),
            (
                CalibrationJson {
                    scale: MAX_SCALE * 1.001,
                    ..good
                },
                "scale",
            ),
            (
                CalibrationJson {
                    scale: -1.0,
                    ..good
                },
                "scale",
            ),
        ];
        for (json, field) in cases {
            let e = Calibration::from_json(&json).unwrap_err();
            assert!(e.starts_with(field), "{e}");
        }
        // The bounds themselves are accepted.
        let edge = CalibrationJson {
            offset: [MAX_OFFSET_M, -MAX_OFFSET_M, 0.0],
            scale: MAX_SCALE,
            ..good
        };
        assert!(Calibration::from_json(&edge).is_ok());
        let scaled = CalibrationJson {
            rotation: [0.0, 0.0, 0.0, 2.0],
            ..good
        };
        assert_eq!(
            Calibration::from_json(&scaled).unwrap().to_json().rotation,
            [0.0, 0.0, 0.0, 1.0]
        );
    }

    /// A client that hangs up mid-install drops the future: the file and memory must still
    /// end up agreeing on the new calibration.
    #[tokio::test]
    async fn a_dropped_install_still_ends_with_file_and_memory_agreeing() {
        let dir = TempDir::new("calibration-drop");
        let path = dir.file("calibration.json");
        let store = CalibrationStore::open(path.clone()).unwrap();
        let new = Calibration::default().capture(
            &raw([0.0, 0.1, 0.2], DQuat::from_rotation_z(0.4)),
            DVec3::new(1.0, 2.0, 3.0),
        );
        // Polled once (the work starts), then dropped.
        let mut install = Box::pin(store.install(new));
        let first = std::future::poll_fn(|cx| {
            std::task::Poll::Ready(std::future::Future::poll(install.as_mut(), cx))
        })
        .await;
        assert!(first.is_pending(), "the install finished within one poll");
        drop(install);
        let deadline = std::time::Instant::now() + std::time::Duration::from_secs(5);
        loop {
            let on_disk = Calibration::load(&path).ok();
            if on_disk == Some(new) && store.get() == new {
                break;
            }
            assert!(
                std::time::Instant::now() < deadline,
                "file {on_disk:?} and memory {:?} disagree",
                store.get()
            );
            tokio::time::sleep(std::time::Duration::from_millis(10)).await;
        }
    }

    #[test]
    fn a_saved_file_loads_back_and_a_missing_one_is_the_default() {
        let dir = TempDir::new("calibration");
        let path = dir.path().join("sub").join("calibration.json");
        assert_eq!(Calibration::load(&path).unwrap(), Calibration::default());
        let c = Calibration::default().capture(
            &raw([0.0, 0.1, 0.2], DQuat::from_rotation_z(0.4)),
            DVec3::new(1.0, 2.0, 3.0),
        );
        c.save(&path).unwrap();
        assert_eq!(Calibration::load(&path).unwrap(), c);
        std::fs::write(&path, b"{\"scale\": 1}").unwrap();
        let e = Calibration::load(&path).unwrap_err().to_string();
        assert!(e.contains("calibration file"), "{e}");
    }
}
