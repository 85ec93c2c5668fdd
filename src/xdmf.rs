//! The XDMF sidecar that makes ParaView open the HDF5 frames as one time series of points
//! (<https://www.xdmf.org/index.php/XDMF_Model_and_Format>): the particles, and in a scene
//! with spray its drops as a second series (`drops`, with their velocity, diameter and id).

use std::fmt::Write;

use crate::cache::FrameRecord;

/// XDMF 3 text for frames `frame_NNNNNN.h5` in the same folder.
pub fn series(frames: &[FrameRecord]) -> String {
    let mut s = String::from(
        "<?xml version=\"1.0\" ?>\n<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n<Xdmf Version=\"3.0\">\n <Domain>\n  \
         <Grid Name=\"particles\" GridType=\"Collection\" CollectionType=\"Temporal\">\n",
    );
    for (k, f) in frames.iter().enumerate() {
        let n = f.particles;
        let file = format!("frame_{k:06}.h5");
        let item = |dims: &str, ty: &str, prec: u32, name: &str| {
            format!("<DataItem Dimensions=\"{dims}\" NumberType=\"{ty}\" Precision=\"{prec}\" Format=\"HDF\">{file}:/{name}</DataItem>")
        };
        let _ = write!(
            s,
            "   <Grid Name=\"frame_{k:06}\" GridType=\"Uniform\">\n    <Time Value=\"{}\"/>\n    \
             <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"{n}\" NodesPerElement=\"1\"/>\n    \
             <Geometry GeometryType=\"XYZ\">{}</Geometry>\n",
            f.time,
            item(&format!("{n} 3"), "Float", 8, "position")
        );
        for name in &f.datasets {
            let (dims, ty, prec, kind) = match name.as_str() {
                "position" => continue,
                "velocity" => (format!("{n} 3"), "Float", 8, "Vector"),
                "pressure" => (n.to_string(), "Float", 8, "Scalar"),
                "kind" => (n.to_string(), "UChar", 1, "Scalar"),
                "id" => (n.to_string(), "UInt", 4, "Scalar"),
                "film_mass" => (n.to_string(), "Float", 8, "Scalar"),
                "rim" => (n.to_string(), "UChar", 1, "Scalar"),
                _ => continue,
            };
            let _ = writeln!(
                s,
                "    <Attribute Name=\"{name}\" AttributeType=\"{kind}\" Center=\"Node\">{}</Attribute>",
                item(&dims, ty, prec, name)
            );
        }
        s += "   </Grid>\n";
    }
    s += "  </Grid>\n";
    if frames.iter().any(|f| f.datasets.iter().any(|d| d == "drop_diameter")) {
        s += &drop_series(frames);
    }
    s += " </Domain>\n</Xdmf>\n";
    s
}

/// The drops of each frame as points (a frame with none gives an empty grid).
fn drop_series(frames: &[FrameRecord]) -> String {
    let mut s = String::from("  <Grid Name=\"drops\" GridType=\"Collection\" CollectionType=\"Temporal\">\n");
    for (k, f) in frames.iter().enumerate() {
        let m = f.drops;
        let file = format!("frame_{k:06}.h5");
        let item = |dims: &str, ty: &str, prec: u32, name: &str| {
            format!("<DataItem Dimensions=\"{dims}\" NumberType=\"{ty}\" Precision=\"{prec}\" Format=\"HDF\">{file}:/{name}</DataItem>")
        };
        let _ = write!(
            s,
            "   <Grid Name=\"drops_{k:06}\" GridType=\"Uniform\">\n    <Time Value=\"{}\"/>\n    \
             <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"{m}\" NodesPerElement=\"1\"/>\n    \
             <Geometry GeometryType=\"XYZ\">{}</Geometry>\n",
            f.time,
            item(&format!("{m} 3"), "Float", 8, "drop_position")
        );
        for (name, dims, ty, prec, kind) in [
            ("drop_velocity", format!("{m} 3"), "Float", 8, "Vector"),
            ("drop_diameter", m.to_string(), "Float", 8, "Scalar"),
            ("drop_id", m.to_string(), "UInt", 4, "Scalar"),
        ] {
            let _ = writeln!(s, "    <Attribute Name=\"{name}\" AttributeType=\"{kind}\" Center=\"Node\">{}</Attribute>", item(&dims, ty, prec, name));
        }
        s += "   </Grid>\n";
    }
    s += "  </Grid>\n";
    s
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
