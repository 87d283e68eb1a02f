//! The standard SetParameters service of node `/soak`, called by a ROS 2 client
//! in another process (a ros2-client node of its own, on a private loopback
//! domain): an in-range value is accepted and applied, an out-of-range one is
//! refused with the reason.

mod common;

use ros2_client::dds::rustdds::DomainParticipantBuilder;
use ros2_client::rcl_interfaces::{SetParametersRequest, SetParametersResponse};
use ros2_client::{
    qos::History, Context, Name, NodeName, NodeOptions, Parameter, ParameterValue, QosProfile, ServiceMapping,
    ServiceTypeName,
};
use std::time::Duration;

#[test]
fn set_parameters_accepts_in_range_values_and_refuses_others_with_a_reason() {
    let domain_text = common::private_domain(113);
    let domain: u16 = domain_text.parse().unwrap();
    let soak = common::spawn_node(
        &["run", "dam_break", "--until", "1000", "--set", "solver.particle_spacing_m=0.1", "--no-record"],
        &domain_text,
    );

    let (done, results) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let participant =
            DomainParticipantBuilder::new(domain).with_only_networks([std::net::Ipv4Addr::LOCALHOST]).build().unwrap();
        let context = Context::from_domain_participant(participant).unwrap();
        let mut node = context.new_node(NodeName::new("/", "soak_test_client").unwrap(), NodeOptions::new()).unwrap();
        let spinner = node.spinner().unwrap();
        std::thread::spawn(move || futures::executor::block_on(spinner.spin()));
        let qos = QosProfile::publisher_default().history(History::KeepLast { depth: 1 });
        let client = node
            .create_client::<SetParametersRequest, SetParametersResponse>(
                ServiceMapping::Enhanced,
                &Name::new("/soak", "set_parameters").unwrap(),
                &ServiceTypeName::new("rcl_interfaces", "SetParameters"),
                qos.clone(),
                qos,
            )
            .unwrap();
        let request = SetParametersRequest {
            parameter: vec![
                Parameter { name: "solver.cfl_factor".into(), value: ParameterValue::Double(0.5) }.into(),
                Parameter { name: "solver.cfl_factor".into(), value: ParameterValue::Double(3.0) }.into(),
            ],
        };
        let response = futures::executor::block_on(async {
            client.wait_for_service(&node).await;
            let id = client.async_send_request(request).await.map_err(|e| format!("{e:?}"))?;
            client.async_receive_response(id).await.map_err(|e| format!("{e:?}"))
        });
        let _ =
            done.send(response.map(|r| r.results.into_iter().map(|x| (x.successful, x.reason)).collect::<Vec<_>>()));
    });
    let outcome = results.recv_timeout(Duration::from_secs(60));
    // The change applies at the next step boundary.
    std::thread::sleep(Duration::from_millis(500));
    let soak = common::stop(soak);
    let stderr = String::from_utf8_lossy(&soak.stderr);
    let results = outcome.expect("no answer from /soak/set_parameters within 60 s").expect("service call failed");
    assert_eq!(results.len(), 2, "{results:?}");
    assert!(results[0].0, "0.5 should be accepted: {results:?}");
    assert!(!results[1].0 && results[1].1.contains("(0, 1]"), "3.0 should be refused with the range: {results:?}");
    assert!(stderr.contains("solver.cfl_factor = 0.5 from the next step on"), "{stderr}");
}
