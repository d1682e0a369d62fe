//! ParaView frames: VTK XML polydata (`.vtp`), one point per grain with `radius`, `id`, `velocity`
//! and `omega` arrays (binary, base64-encoded), and a `.pvd` collection that lists the frames with
//! their times. In ParaView: open `grains.pvd`, apply Glyph (sphere, scale by `radius`, factor 2).
//! For clumps the points are the member spheres, and `id` is their clump's grain id.

use crate::Particles;
use base64::Engine;

/// A binary (base64) DataArray: the UInt32 byte count, then the little-endian values.
fn data_array(kind: &str, name: &str, components: usize, values: &[u8]) -> String {
    let mut bytes = Vec::with_capacity(4 + values.len());
    bytes.extend_from_slice(&(values.len() as u32).to_le_bytes());
    bytes.extend_from_slice(values);
    format!(
        "<DataArray type=\"{kind}\" Name=\"{name}\" NumberOfComponents=\"{components}\" format=\"binary\">{}</DataArray>\n",
        base64::engine::general_purpose::STANDARD.encode(bytes)
    )
}

fn array_f64(name: &str, components: usize, data: &[f64]) -> String {
    data_array("Float64", name, components, &data.iter().flat_map(|v| v.to_le_bytes()).collect::<Vec<u8>>())
}

fn array_i32(name: &str, data: &[i32]) -> String {
    data_array("Int32", name, 1, &data.iter().flat_map(|v| v.to_le_bytes()).collect::<Vec<u8>>())
}

/// The grains as a `.vtp` document.
pub fn grains_vtp(p: &Particles) -> String {
    spheres_vtp(p, &p.id)
}

/// Clump members as a `.vtp` document: one point per member sphere, its `id` the clump's grain id
/// (colour by it to see the clumps), `velocity` the member's rigid-body velocity.
pub fn members_vtp(c: &crate::clump::Clumps) -> String {
    spheres_vtp(&c.spheres, &c.body_id)
}

/// Spheres with the given ids as a `.vtp` document.
fn spheres_vtp(p: &Particles, ids: &[u32]) -> String {
    let n = p.len();
    let flat = |v: &[crate::Vec3]| v.iter().flat_map(|x| [x.x, x.y, x.z]).collect::<Vec<f64>>();
    let mut s = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt32\">\n<PolyData>\n",
    );
    s += &format!("<Piece NumberOfPoints=\"{n}\" NumberOfVerts=\"{n}\">\n<Points>\n");
    s += &array_f64("position", 3, &flat(&p.position));
    s += "</Points>\n<PointData Scalars=\"radius\">\n";
    s += &array_f64("radius", 1, &p.radius);
    s += &array_i32("id", &ids.iter().map(|&i| i as i32).collect::<Vec<_>>());
    s += &array_f64("velocity", 3, &flat(&p.velocity));
    s += &array_f64("omega", 3, &flat(&p.omega));
    s += "</PointData>\n<Verts>\n";
    s += &array_i32("connectivity", &(0..n as i32).collect::<Vec<_>>());
    s += &array_i32("offsets", &(1..=n as i32).collect::<Vec<_>>());
    s += "</Verts>\n</Piece>\n</PolyData>\n</VTKFile>\n";
    s
}

/// A `.pvd` collection of `(time (s), file name)` frames.
pub fn collection(frames: &[(f64, String)]) -> String {
    let mut s = String::from("<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n<Collection>\n");
    for (t, f) in frames {
        s += &format!("<DataSet timestep=\"{t:.6}\" file=\"{f}\"/>\n");
    }
    s += "</Collection>\n</VTKFile>\n";
    s
}
