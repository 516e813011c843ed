//! Lighting: ambient, a key light (high, ahead) with a Blinn–Phong highlight and a fill light
//! (from behind the robot, so that what faces the camera is lit too).

use super::vec::V3;
use crate::material::Material;

/// Share of the light that reaches every surface.
pub const AMBIENT: f32 = 0.36;
/// Shares of the key and the fill light, by the cosine of the angle to them.
pub const KEY: f32 = 0.44;
pub const FILL: f32 = 0.3;

/// The colour of a surface point: material at local point `local`, unit normal `n`, unit
/// directions to the key and fill lights `lights`, ray direction `d` (camera to point),
/// multiplied by `tint`.
#[inline(always)]
pub fn shade(
    m: &Material,
    local: [f32; 3],
    n: V3,
    lights: &[V3; 2],
    d: V3,
    tint: [f32; 3],
) -> [f32; 3] {
    let albedo = m.albedo(local);
    let lambert = n.dot(lights[0]).max(0.0);
    let k = AMBIENT + KEY * lambert + FILL * n.dot(lights[1]).max(0.0);
    let mut spec = 0.0;
    if m.specular > 0.0 && lambert > 0.0 {
        let h = (lights[0] - d.normalized()).normalized();
        let mut s = n.dot(h).max(0.0);
        for _ in 0..5 {
            s *= s;
        }
        spec = 255.0 * m.specular * s;
    }
    [
        (albedo[0] * k + spec) * tint[0],
        (albedo[1] * k + spec) * tint[1],
        (albedo[2] * k + spec) * tint[2],
    ]
}

/// Clamps and rounds a colour to bytes.
#[inline(always)]
pub fn to_bytes(c: [f32; 3]) -> [u8; 3] {
    c.map(|v| (v + 0.5).clamp(0.0, 255.0) as u8)
}
