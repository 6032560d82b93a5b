//! A delaying TCP relay on its own (agritrain_tests::relay), for trying a delayed link by
//! hand: `relay NETNS|- LISTEN TARGET DELAY_US`.

fn main() {
    let a: Vec<String> = std::env::args().collect();
    if a.len() != 5 {
        eprintln!("usage: relay NETNS|- LISTEN TARGET DELAY_US");
        std::process::exit(2);
    }
    let ns = (a[1] != "-").then_some(a[1].as_str());
    let delay = std::time::Duration::from_micros(a[4].parse().expect("DELAY_US"));
    let _relay = agritrain_tests::relay::Relay::start(
        ns,
        a[2].parse().expect("LISTEN"),
        a[3].parse().expect("TARGET"),
        delay,
    )
    .unwrap_or_else(|e| panic!("{e}"));
    std::thread::park();
}
