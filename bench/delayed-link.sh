#!/usr/bin/env bash
# The main job across a delayed link (numbers for BENCHMARKS.md): two network namespaces
# joined by a veth pair, the coordinator, tractor and seeder on host A, the hopper on
# host B, every byte between the hosts held back DELAY_US each way by the relays of
# tests/src/relay.rs (this kernel has no netem), as tests/tests/coupling/delayed.rs does.
# Needs root and iproute2.
#
#   bench/delayed-link.sh BIN_DIR RELAY_BIN SCENARIO [DELAY_US] [coordinator run flags…]
#   e.g. bench/delayed-link.sh /work/bench-target/release target/debug/examples/relay \
#        scenarios/harmonic-steer.toml 250 --coupling macro --macro-step 0.05
set -euo pipefail
bin=$1 relay=$2 scenario=$3 delay=${4:-250}
shift 4 || shift $#
a=atbA$$ b=atbB$$ addr=10.79.0.1
work=$(mktemp -d)
cleanup() {
    pkill -P $$ 2>/dev/null || true
    ip netns pids "$a" 2>/dev/null | xargs -r kill 2>/dev/null || true
    ip netns pids "$b" 2>/dev/null | xargs -r kill 2>/dev/null || true
    ip netns del "$a" 2>/dev/null || true
    ip netns del "$b" 2>/dev/null || true
    rm -rf "$work"
}
trap cleanup EXIT
ip netns add "$a"
ip netns add "$b"
ip link add "v$a" netns "$a" type veth peer name "v$b" netns "$b"
ip -n "$a" addr add "$addr/24" dev "v$a"
ip -n "$b" addr add 10.79.0.2/24 dev "v$b"
for n in "$a" "$b"; do ip -n "$n" link set lo up; done
ip -n "$a" link set "v$a" up
ip -n "$b" link set "v$b" up
for p in 7447 7448 7449; do
    "$relay" "$a" "$addr:1$p" "127.0.0.1:$p" "$delay" &
done
printf '5a%.0s' $(seq 32) > "$work/token"
common=(--token-file "$work/token" --wait 60)
ip netns exec "$a" "$bin/coordinator" run "$scenario" --out "$work/run" --no-spawn --quiet \
    --rerun off --node-timeout 60 --token-file "$work/token" --listen tcp/127.0.0.1:7447 "$@" \
    > "$work/coordinator.log" 2>&1 &
coordinator=$!
sleep 0.5
began=$(date +%s.%N)
ip netns exec "$a" "$bin/tractor-node" --connect tcp/127.0.0.1:7447 --listen tcp/127.0.0.1:7448 "${common[@]}" &
ip netns exec "$a" "$bin/seeder-node" --connect tcp/127.0.0.1:7447 --listen tcp/127.0.0.1:7449 "${common[@]}" &
ip netns exec "$b" "$bin/hopper-node" --connect "tcp/$addr:17447" --connect "tcp/$addr:17448" \
    --connect "tcp/$addr:17449" --listen tcp/127.0.0.1:0 "${common[@]}" &
wait "$coordinator" || { cat "$work/coordinator.log"; exit 1; }
ended=$(date +%s.%N)
duration=$(grep -m1 '^duration' "$work/run/scenario.toml" | sed 's/duration = *\([0-9.]*\).*/\1/')
python3 -c "w=$ended-$began; print(f'{w:.2f} s wall (nodes started to coordinator done) for $duration s: {$duration/w:.1f}x real time, delay $delay us each way')"
