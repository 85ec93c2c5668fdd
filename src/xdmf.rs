//! The XDMF sidecar that makes ParaView open the HDF5 frames as one time series of points
//! (<https://www.xdmf.org/index.php/XDMF_Model_and_Format>): the particles, and in a scene
//! with spray its drops as a second series (`drops`, with their velocity, diameter and id).

use std::fmt::Write;

use crate::cache::FrameRecord;

/// XDMF 3 text for frames `frame_NNNNNN.h5` in the same folder.
pub fn series(frames: &[FrameRecord]) -> String {
    let mut s = String::from("<?xml version=\"1.0\" ?>\n<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n<Xdmf Version=\"3.0\">\n <Domain>\n");
    s += "  <Grid Name=\"particles\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
    for (k, f) in frames.iter().enumerate() {
        let n = f.particles;
        let attributes: Vec<Attribute> = f
            .datasets
            .iter()
            .filter_map(|name| {
                let (vector, ty, prec) = match name.as_str() {
                    "velocity" => (true, "Float", 8),
                    "pressure" | "film_mass" => (false, "Float", 8),
                    "kind" | "rim" => (false, "UChar", 1),
                    "id" => (false, "UInt", 4),
                    _ => return None,
                };
                Some(Attribute { name, vector, ty, prec })
            })
            .collect();
        grid(&mut s, &format!("frame_{k:06}"), k, f.time, n, "position", &attributes);
    }
    s += "  </Grid>\n";
    if frames.iter().any(|f| f.datasets.iter().any(|d| d == "drop_diameter")) {
        // The drops of each frame as points (a frame with none gives an empty grid).
        s += "  <Grid Name=\"drops\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
        let attributes = [
            Attribute { name: "drop_velocity", vector: true, ty: "Float", prec: 8 },
            Attribute { name: "drop_diameter", vector: false, ty: "Float", prec: 8 },
            Attribute { name: "drop_id", vector: false, ty: "UInt", prec: 4 },
        ];
        for (k, f) in frames.iter().enumerate() {
            grid(&mut s, &format!("drops_{k:06}"), k, f.time, f.drops, "drop_position", &attributes);
        }
        s += "  </Grid>\n";
    }
    s += " </Domain>\n</Xdmf>\n";
    s
}

/// A point attribute of a grid: its dataset, a 3-vector or a scalar, its number type and
/// precision (bytes).
struct Attribute<'a> {
    name: &'a str,
    vector: bool,
    ty: &'static str,
    prec: u32,
}

/// One time step's grid `name`: the `n` points of dataset `position` in frame `k`'s file at
/// `time` (s), with `attributes`.
fn grid(s: &mut String, name: &str, k: usize, time: f64, n: usize, position: &str, attributes: &[Attribute]) {
    let file = format!("frame_{k:06}.h5");
    let item = |dims: &str, ty: &str, prec: u32, name: &str| {
        format!("<DataItem Dimensions=\"{dims}\" NumberType=\"{ty}\" Precision=\"{prec}\" Format=\"HDF\">{file}:/{name}</DataItem>")
    };
    let _ = write!(
        s,
        "   <Grid Name=\"{name}\" GridType=\"Uniform\">\n    <Time Value=\"{time}\"/>\n    \
         <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"{n}\" NodesPerElement=\"1\"/>\n    \
         <Geometry GeometryType=\"XYZ\">{}</Geometry>\n",
        item(&format!("{n} 3"), "Float", 8, position)
    );
    for a in attributes {
        let (dims, kind) = if a.vector { (format!("{n} 3"), "Vector") } else { (n.to_string(), "Scalar") };
        let _ = writeln!(s, "    <Attribute Name=\"{}\" AttributeType=\"{kind}\" Center=\"Node\">{}</Attribute>", a.name, item(&dims, a.ty, a.prec, a.name));
    }
    *s += "   </Grid>\n";
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(drops: Option<usize>) -> FrameRecord {
        let mut datasets: Vec<String> = ["position", "velocity", "pressure", "kind", "id"].iter().map(|s| s.to_string()).collect();
        if drops.is_some() {
            datasets.extend(["drop_position", "drop_velocity", "drop_diameter", "drop_id"].iter().map(|s| s.to_string()));
        }
        FrameRecord { time: 0.002, step: 20, particles: 7, drops: drops.unwrap_or(0), datasets }
    }

    /// Frames with spray get a second time series, `drops`, each grid as many points as the
    /// frame has drops, its attributes in the frame's file; frames without spray get none.
    #[test]
    fn spray_frames_add_a_drops_series() {
        let plain = series(&[record(None), record(None)]);
        assert!(!plain.contains("drops"), "{plain}");
        let s = series(&[record(Some(0)), record(Some(3))]);
        assert_eq!(s.matches("<Grid Name=\"drops_").count(), 2);
        assert!(s.contains("<Grid Name=\"drops\" GridType=\"Collection\" CollectionType=\"Temporal\">"));
        assert!(s.contains("NumberOfElements=\"3\""), "{s}");
        assert!(s.contains("Dimensions=\"3 3\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">frame_000001.h5:/drop_position"));
        assert!(s.contains("Dimensions=\"3\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">frame_000001.h5:/drop_diameter"));
        assert_eq!(s.matches("<Grid ").count(), 2 + 1 + 2 + 1, "two collections of two frames");
        assert!(s.trim_end().ends_with("</Domain>\n</Xdmf>") || s.ends_with(" </Domain>\n</Xdmf>\n"));
    }
}
