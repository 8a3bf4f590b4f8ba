//! An independent decoder of the binary frame of `docs/wire.md` (written from the document,
//! not from the server's encoder), and a viewer-side particle set that applies its events.

use std::collections::HashMap;

#[derive(Debug, Clone, PartialEq)]
pub struct ContainerRecord {
    pub position: [f32; 3],
    pub orientation: [f32; 4],
    pub volume_ml: f32,
    pub max_volume_ml: f32,
    pub surface_y: f32,
    pub holder: u16,
    pub surface: Vec<[f32; 3]>,
    /// Concave containers only (section 4).
    pub regions: Vec<RegionRecord>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct RegionRecord {
    pub volume_ml: f32,
    pub level: f32,
    pub level_group: u16,
    pub surface_group: u16,
    pub has_surface: bool,
    pub surface: Vec<[f32; 3]>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Emission {
    pub id: u32,
    pub p0: [f32; 3],
    pub v0: [f32; 3],
    pub t0: f64,
}

#[derive(Debug, Clone, PartialEq)]
pub struct End {
    pub id: u32,
    pub reason: u8,
    pub container: u16,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    pub flags: u32,
    pub time: f64,
    pub step: u64,
    /// initial, emitted, in containers, in flight, spilled, drift (mL)
    pub ledger: [f64; 6],
    pub containers: Vec<ContainerRecord>,
    pub emissions: Vec<Emission>,
    pub ends: Vec<End>,
}

impl Frame {
    pub fn paused(&self) -> bool {
        self.flags & 1 != 0
    }
    pub fn resync(&self) -> bool {
        self.flags & 2 != 0
    }
}

struct Reader<'a> {
    b: &'a [u8],
    at: usize,
}

impl Reader<'_> {
    fn take<const N: usize>(&mut self) -> Result<[u8; N], String> {
        let end = self.at + N;
        let bytes = self
            .b
            .get(self.at..end)
            .ok_or(format!("frame ends at {} (wanted {end})", self.b.len()))?;
        self.at = end;
        Ok(bytes.try_into().expect("N bytes"))
    }
    fn u8(&mut self) -> Result<u8, String> {
        Ok(self.take::<1>()?[0])
    }
    fn u16(&mut self) -> Result<u16, String> {
        Ok(u16::from_le_bytes(self.take()?))
    }
    fn u32(&mut self) -> Result<u32, String> {
        Ok(u32::from_le_bytes(self.take()?))
    }
    fn u64(&mut self) -> Result<u64, String> {
        Ok(u64::from_le_bytes(self.take()?))
    }
    fn f32(&mut self) -> Result<f32, String> {
        Ok(f32::from_le_bytes(self.take()?))
    }
    fn f64(&mut self) -> Result<f64, String> {
        Ok(f64::from_le_bytes(self.take()?))
    }
    fn vec3(&mut self) -> Result<[f32; 3], String> {
        Ok([self.f32()?, self.f32()?, self.f32()?])
    }
}

pub fn decode(b: &[u8]) -> Result<Frame, String> {
    let mut r = Reader { b, at: 0 };
    let (version, kind) = (r.u8()?, r.u8()?);
    if (version, kind) != (2, 1) {
        return Err(format!("version {version}, kind {kind}"));
    }
    let count = r.u16()?;
    let flags = r.u32()?;
    let time = r.f64()?;
    let step = r.u64()?;
    let mut ledger = [0.0; 6];
    for v in &mut ledger {
        *v = r.f64()?;
    }
    let mut containers = Vec::new();
    for _ in 0..count {
        let position = r.vec3()?;
        let orientation = [r.f32()?, r.f32()?, r.f32()?, r.f32()?];
        let (volume_ml, max_volume_ml, surface_y) = (r.f32()?, r.f32()?, r.f32()?);
        let s = r.u16()?;
        let holder = r.u16()?;
        let surface = (0..s).map(|_| r.vec3()).collect::<Result<_, _>>()?;
        let region_count = r.u16()?;
        let _reserved = r.u16()?;
        let regions = (0..region_count)
            .map(|_| {
                let (volume_ml, level) = (r.f32()?, r.f32()?);
                let (level_group, surface_group) = (r.u16()?, r.u16()?);
                let flags = r.u8()?;
                let _pad = r.u8()?;
                let s = r.u16()?;
                Ok(RegionRecord {
                    volume_ml,
                    level,
                    level_group,
                    surface_group,
                    has_surface: flags & 1 != 0,
                    surface: (0..s).map(|_| r.vec3()).collect::<Result<_, String>>()?,
                })
            })
            .collect::<Result<_, String>>()?;
        containers.push(ContainerRecord {
            position,
            orientation,
            volume_ml,
            max_volume_ml,
            surface_y,
            holder,
            surface,
            regions,
        });
    }
    let e = r.u32()?;
    let emissions = (0..e)
        .map(|_| {
            Ok(Emission {
                id: r.u32()?,
                p0: r.vec3()?,
                v0: r.vec3()?,
                t0: r.f64()?,
            })
        })
        .collect::<Result<_, String>>()?;
    let k = r.u32()?;
    let ends = (0..k)
        .map(|_| {
            let id = r.u32()?;
            let reason = r.u8()?;
            let _pad = r.u8()?;
            Ok(End {
                id,
                reason,
                container: r.u16()?,
            })
        })
        .collect::<Result<_, String>>()?;
    if r.at != b.len() {
        return Err(format!("{} bytes left over", b.len() - r.at));
    }
    Ok(Frame {
        flags,
        time,
        step,
        ledger,
        containers,
        emissions,
        ends,
    })
}

/// The particles a viewer believes are in flight, from emissions and ends.
#[derive(Debug, Default)]
pub struct Particles {
    pub live: HashMap<u32, Emission>,
}

impl Particles {
    pub fn apply(&mut self, f: &Frame) {
        if f.resync() {
            self.live.clear();
        }
        for e in &f.emissions {
            self.live.insert(e.id, e.clone());
        }
        for end in &f.ends {
            self.live.remove(&end.id);
        }
    }
}
