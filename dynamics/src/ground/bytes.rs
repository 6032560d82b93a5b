//! The canonical bytes of a ground: a hand-written little-endian encoding (no serde
//! format, whose output may change between versions), so that a caller can hash it.
//! Layout: the magic "agritrain-ground-1", then a kind tag byte and each parameter:
//! f64 as its IEEE bits (u64 LE), counts as u64 LE, an absent option as one zero byte.

use super::{Ground, Rough};

struct Out(Vec<u8>);

impl Out {
    fn u8(&mut self, v: u8) {
        self.0.push(v);
    }
    fn u64(&mut self, v: u64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn f64(&mut self, v: f64) {
        self.u64(v.to_bits());
    }
    fn rough(&mut self, r: &Option<Rough>) {
        match r {
            None => self.u8(0),
            Some(r) => {
                self.u8(1);
                let s = r.spec();
                self.u8(s.class as u8);
                self.u64(s.seed);
            }
        }
    }
}

pub(super) fn encode(g: &Ground) -> Vec<u8> {
    let mut o = Out(b"agritrain-ground-1".to_vec());
    match g {
        Ground::Flat => o.u8(0),
        Ground::Plane { plane, roughness } => {
            o.u8(1);
            let s = plane.spec();
            o.f64(s.grade);
            o.f64(s.cross);
            o.rough(roughness);
        }
        Ground::Grid { grid, roughness } => {
            o.u8(2);
            let d = grid.data();
            o.u64(d.ncols as u64);
            o.u64(d.nrows as u64);
            o.f64(d.xllcorner);
            o.f64(d.yllcorner);
            o.f64(d.cellsize);
            match d.nodata {
                None => o.u8(0),
                Some(v) => {
                    o.u8(1);
                    o.f64(v);
                }
            }
            for &v in &d.values {
                o.f64(v);
            }
            o.rough(roughness);
        }
        Ground::Rough(r) => {
            o.u8(3);
            o.rough(&Some(r.clone()));
        }
    }
    o.0
}
