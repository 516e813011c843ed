//! Zenoh over TLS with mutual authentication and access control, with the documented example
//! configurations (`docs/zenoh/router-tls-acl.json5`, `docs/zenoh/client-tls.json5`) and
//! certificates made for the test at run time (`openssl`): hosts with certificates from the
//! CA talk; a peer without a certificate, or with one from another CA, is refused; only the
//! inference host's (`workstation`) `ARM_VELOCITY_CMD` reaches the arm's host.

#![cfg(feature = "zenoh")]

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

use bus::conformance::{collect, WAIT};
use bus::zenoh::Router;
use bus::{Bus, ZenohBus};

const DOCS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../docs/zenoh");

fn openssl(dir: &Path, args: &[&str]) {
    let out = Command::new("openssl")
        .args(args)
        .current_dir(dir)
        .output()
        .expect("running openssl");
    assert!(
        out.status.success(),
        "openssl {}: {}",
        args.join(" "),
        String::from_utf8_lossy(&out.stderr)
    );
}

/// A CA `name` in `dir`: `name.pem`, `name.key`.
fn ca(dir: &Path, name: &str) {
    openssl(
        dir,
        &[
            "req",
            "-x509",
            "-newkey",
            "ec",
            "-pkeyopt",
            "ec_paramgen_curve:prime256v1",
            "-nodes",
            "-days",
            "2",
            "-subj",
            &format!("/CN={name}"),
            "-keyout",
            &format!("{name}.key"),
            "-out",
            &format!("{name}.pem"),
        ],
    );
}

/// A certificate for `cn` signed by the CA `by`: `cn.pem`, `cn.key`, valid for 127.0.0.1.
fn issue(dir: &Path, cn: &str, by: &str) {
    std::fs::write(
        dir.join(format!("{cn}.ext")),
        "subjectAltName=IP:127.0.0.1\n",
    )
    .unwrap();
    openssl(
        dir,
        &[
            "req",
            "-newkey",
            "ec",
            "-pkeyopt",
            "ec_paramgen_curve:prime256v1",
            "-nodes",
            "-subj",
            &format!("/CN={cn}"),
            "-keyout",
            &format!("{cn}.key"),
            "-out",
            &format!("{cn}.csr"),
        ],
    );
    openssl(
        dir,
        &[
            "x509",
            "-req",
            "-in",
            &format!("{cn}.csr"),
            "-CA",
            &format!("{by}.pem"),
            "-CAkey",
            &format!("{by}.key"),
            "-CAcreateserial",
            "-days",
            "2",
            "-extfile",
            &format!("{cn}.ext"),
            "-out",
            &format!("{cn}.pem"),
        ],
    );
}

/// The documented example `file`, its `certs/…` paths pointing into `certs`.
fn example(file: &str, certs: &Path, rename: &[(&str, &str)]) -> String {
    let mut text = std::fs::read_to_string(Path::new(DOCS).join(file)).unwrap();
    for (from, to) in rename {
        text = text.replace(from, to);
    }
    text.replace("\"certs/", &format!("\"{}/", certs.display()))
}

/// A client config for host `cn` (certificate `cn.pem`) trusting the CA `ca`.
fn client_config(dir: &Path, cn: &str, ca: &str) -> PathBuf {
    let text = example(
        "client-tls.json5",
        dir,
        &[
            ("certs/host.", &format!("certs/{cn}.")),
            ("certs/ca.pem", &format!("certs/{ca}.pem")),
        ],
    );
    let path = dir.join(format!("client-{cn}.json5"));
    std::fs::write(&path, text).unwrap();
    path
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

#[test]
fn mutual_tls_refuses_strangers_and_only_the_inference_host_commands_the_arm() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("zenoh_tls");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    ca(&dir, "ca");
    ca(&dir, "rogue-ca");
    for cn in ["router", "robot", "workstation", "laptop"] {
        issue(&dir, cn, "ca");
    }
    issue(&dir, "intruder", "rogue-ca");

    let router_config = dir.join("router.json5");
    std::fs::write(&router_config, example("router-tls-acl.json5", &dir, &[])).unwrap();
    let endpoint = format!("tls/127.0.0.1:{}", free_port());
    let _router = Router::start(std::slice::from_ref(&endpoint), Some(&router_config)).unwrap();
    let open = |cn: &str, ca: &str, mode: &str| {
        let config = client_config(&dir, cn, ca);
        ZenohBus::open(&format!(
            "zenoh://?mode={mode}&connect={endpoint}&config={}",
            config.display()
        ))
        .unwrap()
    };
    let robot = open("robot", "ca", "client");
    let workstation = open("workstation", "ca", "client");
    let laptop = open("laptop", "ca", "client");

    let (_cmds, cmds) = collect(&robot, "ARM_VELOCITY_CMD");
    let (_joints, joints) = collect(&robot, "JOINT_STATE");
    // The laptop is connected and may publish data: its joint state arrives...
    assert!(laptop.wait_for_subscribers("JOINT_STATE", WAIT).unwrap());
    laptop
        .publish("ARM_VELOCITY_CMD", b"from the laptop")
        .unwrap();
    laptop.publish("JOINT_STATE", b"laptop").unwrap();
    assert_eq!(joints.recv_timeout(WAIT).unwrap().1, b"laptop");
    // ...but its command does not (it would have come first: commands go at real-time
    // priority, ahead of data on the same link).
    assert!(workstation
        .wait_for_subscribers("ARM_VELOCITY_CMD", WAIT)
        .unwrap());
    workstation
        .publish("ARM_VELOCITY_CMD", b"from the inference host")
        .unwrap();
    assert_eq!(
        cmds.recv_timeout(WAIT).unwrap().1,
        b"from the inference host"
    );
    assert!(cmds.recv_timeout(Duration::from_millis(500)).is_err());

    // Strangers, as peers (which do not wait for the router to open): a certificate from
    // another CA, and no certificate at all. Neither ever reaches the robot's subscriber.
    let intruder = open("intruder", "ca", "peer");
    let no_cert_config = dir.join("no-cert.json5");
    std::fs::write(
        &no_cert_config,
        format!(
            "{{ transport: {{ link: {{ tls: {{ root_ca_certificate: \"{}/ca.pem\" }} }} }} }}",
            dir.display()
        ),
    )
    .unwrap();
    let anonymous = ZenohBus::open(&format!(
        "zenoh://?mode=peer&connect={endpoint}&config={}",
        no_cert_config.display()
    ))
    .unwrap();
    for stranger in [&intruder, &anonymous] {
        assert!(
            !stranger
                .wait_for_subscribers("JOINT_STATE", Duration::from_secs(3))
                .unwrap(),
            "a stranger reached the robot"
        );
        stranger.publish("JOINT_STATE", b"stranger").unwrap();
    }
    assert!(joints.recv_timeout(Duration::from_millis(500)).is_err());
}
