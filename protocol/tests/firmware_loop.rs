//! The wire lengths of the firmware example's messages (`examples/firmware_loop.rs`,
//! the board-side loop of PROTOCOL.md section 6, which `cargo test` runs itself).

/// The wire lengths PROTOCOL.md section 6 quotes for the baud-rate budget.
#[test]
fn a_command_is_20_bytes_and_a_report_45_on_the_wire() {
    use nhwmm_protocol::{encode, Frame, Message};
    let pwm = Message::Pwm { duties: [1023; 4] };
    let report = Message::Report {
        ack: u32::MAX,
        tick: u32::MAX,
        status: 0xff,
        counts: [-1; 4],
        applied: [-1; 4],
    };
    let len = |msg| encode(&Frame { seq: u32::MAX, msg }).len();
    assert_eq!(len(pwm), 20);
    assert_eq!(len(report), 45);
}
