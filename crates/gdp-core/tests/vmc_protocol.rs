//! What `gdp_core::live::vmc` sends, read back by an OSC implementation that is not ours (rosc).

use std::net::UdpSocket;
use std::time::Duration;

use gdp_core::live::vmc::{frame_bundle, VmcNames, VmcSender};
use proptest::prelude::*;
use rosc::{OscPacket, OscType};

/// The bundle's messages as (address, arguments).
fn messages(datagram: &[u8]) -> Vec<(String, Vec<OscType>)> {
    let (rest, packet) = rosc::decoder::decode_udp(datagram).expect("an OSC packet");
    assert!(rest.is_empty(), "{} bytes after the packet", rest.len());
    let OscPacket::Bundle(bundle) = packet else {
        panic!("a message where a bundle was expected")
    };
    assert_eq!((bundle.timetag.seconds, bundle.timetag.fractional), (0, 1));
    bundle
        .content
        .into_iter()
        .map(|p| match p {
            OscPacket::Message(m) => (m.addr, m.args),
            OscPacket::Bundle(_) => panic!("a nested bundle"),
        })
        .collect()
}

#[test]
fn a_frame_arrives_as_one_bundle_a_vmc_receiver_applies() {
    let receiver = UdpSocket::bind("127.0.0.1:0").unwrap();
    receiver
        .set_read_timeout(Some(Duration::from_secs(5)))
        .unwrap();
    let names: Vec<String> = ["jawOpen", "mouthClose", "mouthFunnel"]
        .map(String::from)
        .into();
    let sender = VmcSender::new(
        &receiver.local_addr().unwrap().to_string(),
        &names,
        VmcNames::Pascal,
    )
    .unwrap();
    sender.send(1.25, &[0.5, 0.0, 0.125], None).unwrap();
    let mut buf = [0u8; 65_536];
    let n = receiver.recv(&mut buf).expect("a datagram");
    let got = messages(&buf[..n]);
    let blend = |name: &str, v: f32| {
        (
            "/VMC/Ext/Blend/Val".to_string(),
            vec![OscType::String(name.into()), OscType::Float(v)],
        )
    };
    assert_eq!(
        got,
        vec![
            ("/VMC/Ext/OK".to_string(), vec![OscType::Int(1)]),
            ("/VMC/Ext/T".to_string(), vec![OscType::Float(1.25)]),
            blend("JawOpen", 0.5),
            blend("MouthClose", 0.0),
            blend("MouthFunnel", 0.125),
            ("/VMC/Ext/Blend/Apply".to_string(), vec![]),
        ]
    );
}

proptest! {
    #[test]
    fn any_names_and_weights_read_back_the_same(
        pairs in proptest::collection::vec(("[ -~]{0,40}", proptest::num::f32::ANY), 0..80),
        time in 0.0f64..1e6,
    ) {
        let names: Vec<String> = pairs.iter().map(|(n, _)| n.clone()).collect();
        let weights: Vec<f32> = pairs.iter().map(|(_, w)| *w).collect();
        let got = messages(&frame_bundle(&names, time, &weights, None));
        prop_assert_eq!(got.len(), names.len() + 3);
        prop_assert_eq!(&got[1].1, &vec![OscType::Float(time as f32)]);
        for ((addr, args), (name, w)) in got[2..].iter().zip(&pairs) {
            prop_assert_eq!(addr, "/VMC/Ext/Blend/Val");
            prop_assert_eq!(&args[0], &OscType::String(name.clone()));
            match &args[1] {
                OscType::Float(v) => prop_assert_eq!(v.to_bits(), w.to_bits()),
                other => prop_assert!(false, "a weight read as {:?}", other),
            }
        }
        prop_assert_eq!(&got.last().unwrap().0, "/VMC/Ext/Blend/Apply");
    }
}
