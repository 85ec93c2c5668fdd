//! A pinhole camera.

use glam::Vec3;
use serde::{Deserialize, Serialize};

/// Where the camera is and what it sees. Positions in metres, scene coordinates (z up).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Camera {
    /// Eye position (m).
    pub position: [f32; 3],
    /// Point looked at (m).
    pub target: [f32; 3],
    /// Vertical field of view (degrees). Default 40.
    #[serde(default = "default_fov")]
    pub fov_deg: f32,
}

fn default_fov() -> f32 {
    40.0
}

/// A camera set up for an image size: turns pixel coordinates into ray directions.
pub struct Projection {
    pub origin: Vec3,
    forward: Vec3,
    right: Vec3,
    up: Vec3,
    tan_half: f32,
    aspect: f32,
    width: f32,
    height: f32,
}

impl Projection {
    pub fn new(cam: &Camera, width: u32, height: u32) -> Self {
        let origin = Vec3::from(cam.position);
        let forward = (Vec3::from(cam.target) - origin).normalize();
        let world_up = if forward.z.abs() > 0.999 { Vec3::Y } else { Vec3::Z };
        let right = forward.cross(world_up).normalize();
        let up = right.cross(forward);
        Self {
            origin,
            forward,
            right,
            up,
            tan_half: (cam.fov_deg.to_radians() * 0.5).tan(),
            aspect: width as f32 / height as f32,
            width: width as f32,
            height: height as f32,
        }
    }

    /// Unit direction through image point (`x`, `y`) in pixels, y down from the top row.
    pub fn direction(&self, x: f32, y: f32) -> Vec3 {
        let sx = (2.0 * x / self.width - 1.0) * self.tan_half * self.aspect;
        let sy = (1.0 - 2.0 * y / self.height) * self.tan_half;
        (self.forward + self.right * sx + self.up * sy).normalize()
    }

    /// Pixel coordinates (x right, y down) of a world point in front of the camera.
    pub fn project(&self, p: Vec3) -> Option<(f32, f32)> {
        let d = p - self.origin;
        let z = d.dot(self.forward);
        if z <= 0.0 {
            return None;
        }
        let sx = d.dot(self.right) / z / (self.tan_half * self.aspect);
        let sy = d.dot(self.up) / z / self.tan_half;
        Some(((sx + 1.0) * 0.5 * self.width, (1.0 - sy) * 0.5 * self.height))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn centre_pixel_looks_at_target_and_project_inverts_direction() {
        let cam = Camera { position: [1.0, -2.0, 0.5], target: [0.0, 0.0, 0.2], fov_deg: 35.0 };
        let p = Projection::new(&cam, 512, 384);
        let d = p.direction(256.0, 192.0);
        let want = (Vec3::from(cam.target) - Vec3::from(cam.position)).normalize();
        assert!((d - want).length() < 1e-6);
        let q = p.origin + p.direction(100.0, 300.0) * 3.0;
        let (x, y) = p.project(q).unwrap();
        assert!((x - 100.0).abs() < 1e-2 && (y - 300.0).abs() < 1e-2, "{x} {y}");
    }
}
