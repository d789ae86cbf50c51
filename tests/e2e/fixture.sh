# Shared by tests/e2e/run.sh and bench/web_speed.sh (sourced, not run): the data and the
# server the page is driven against.

# e2e_data CBRTF DIR: ten phantoms of seed 1 as the KB (MobileNet image features) in
# DIR/phantoms and DIR/kb.sqlite, and one unseen phantom (seed 1001) in DIR/query.
e2e_data() {
  local cbrtf=$1 data=$2
  mkdir -p "$data"
  "$cbrtf" phantom --count 10 --seed 1 --quiet --out "$data/phantoms"
  "$cbrtf" phantom --count 1 --seed 1001 --quiet --out "$data/query"
  "$cbrtf" kb build --quiet --out "$data/kb.sqlite" "$data/phantoms"
  "$cbrtf" kb features --quiet --kb "$data/kb.sqlite"
}

# e2e_serve CBRTF DIR OUT [FOLDER...]: `cbrtf serve` on a free port over DIR's query
# phantom first, the KB's phantoms and any further data folders; sets $url and $server (the
# pid) and kills the server on exit.
e2e_serve() {
  local cbrtf=$1 data=$2 out=$3
  shift 3
  local more=()
  for folder in "$@"; do more+=(--data "$folder"); done
  "$cbrtf" serve --kb "$data/kb.sqlite" --data "$data/query" --data "$data/phantoms" "${more[@]}" --port 0 \
    > "$out/serve.out" 2> "$out/serve.err" &
  server=$!
  trap 'kill $server 2>/dev/null || true' EXIT
  url=""
  for _ in $(seq 1 100); do
    url=$(head -n 1 "$out/serve.out" 2>/dev/null || true)
    [ -n "$url" ] && break
    kill -0 "$server" 2>/dev/null || { cat "$out/serve.err" >&2; echo "e2e: FAILED: cbrtf serve exited" >&2; return 1; }
    sleep 0.2
  done
  [ -n "$url" ] || { echo "e2e: FAILED: cbrtf serve printed no URL" >&2; return 1; }
  echo "e2e: server at $url"
}
