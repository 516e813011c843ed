//! The test vectors of NOTES.md (checked there against lcm-gen 1.3.1's C output), generated
//! from `notes_vectors.lcm` (two packages in one file).

use lcmtypes::Message;
use lcmtypes_test::demo::Point;
use lcmtypes_test::exlcm::Temperature;

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

#[test]
fn exlcm_temperature_t() {
    assert_eq!(Temperature::TYPE_NAME, "exlcm.temperature_t");
    assert_eq!(Temperature::FINGERPRINT, 0xa07f_a3d6_4cbe_a6ea);
    let t = Temperature {
        utime: 1,
        degCelsius: 2.5,
    };
    let bytes = t.encode().unwrap();
    assert_eq!(
        hex(&bytes),
        "a07fa3d64cbea6ea".to_owned() + "0000000000000001" + "4004000000000000"
    );
    assert_eq!(t.encoded_size(), 24);
    assert_eq!(Temperature::decode(&bytes).unwrap(), t);
}

#[test]
fn demo_point_t() {
    assert_eq!(Point::TYPE_NAME, "demo.point_t");
    assert_eq!(Point::FINGERPRINT, 0xcc0c_3e6f_ee75_01b9);
    let p = Point {
        utime: 0,
        x: [1.0, 2.0, 3.0],
        name: "hello".into(),
    };
    let bytes = p.encode().unwrap();
    assert_eq!(bytes.len(), 50);
    assert_eq!(p.encoded_size(), 50);
    assert_eq!(
        hex(&bytes),
        "cc0c3e6fee7501b9".to_owned()
            + "0000000000000000"
            + "3ff0000000000000"
            + "4000000000000000"
            + "4008000000000000"
            + "00000006"
            + "68656c6c6f00"
    );
    assert_eq!(Point::decode(&bytes).unwrap(), p);
}

#[test]
fn both_are_in_the_type_table() {
    for (name, fingerprint) in [
        ("exlcm.temperature_t", 0xa07f_a3d6_4cbe_a6ea),
        ("demo.point_t", 0xcc0c_3e6f_ee75_01b9),
    ] {
        let t = lcmtypes_test::TYPES
            .iter()
            .find(|t| t.name == name)
            .unwrap_or_else(|| panic!("{name} is not in lcmtypes_test::TYPES"));
        assert_eq!(t.fingerprint, fingerprint, "{name}");
    }
}
