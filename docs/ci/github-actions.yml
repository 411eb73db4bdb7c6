# tubecert CI gate for GitHub Actions (.github/workflows/tubecert.yml).
# The falsification campaign runs as a matrix of shards; the gate job merges
# them (a missing shard or a mismatched one fails it), then certifies every
# scenario with the merged campaign bound into its certificate (a failing
# case fails the gate, annotated with its replay command) and publishes
# JUnit, annotations, certificates, attestations and the counterexamples
# (regressions/, ready to commit). Forks get no secrets: --unsigned there.
name: tubecert
on: [push, pull_request]
env:
  TUBECERT: ./target/release/tubecert
  SCENARIOS: scenarios/head-on-swap.toml scenarios/paper-robots-2d.toml
  CAMPAIGN: scenarios/head-on-swap.toml
  CASES: "512"
  SHARDS: "4"
jobs:
  falsify:
    runs-on: ubuntu-latest
    strategy:
      matrix:
        shard: [1, 2, 3, 4]
    steps:
      - uses: actions/checkout@v4
      - run: cargo build --release --locked
      - name: falsification shard (re-runs the committed regressions/ first)
        run: |
          "$TUBECERT" plan "$CAMPAIGN" -o campaign.plan.json --quiet
          # Exit 1 (a case failed) still uploads the report: the gate fails on it.
          "$TUBECERT" falsify "$CAMPAIGN" campaign.plan.json --cases "$CASES" --seed 1 \
            --shard ${{ matrix.shard }}/$SHARDS -o shard-${{ matrix.shard }}.json --quiet || [ $? -eq 1 ]
      - uses: actions/upload-artifact@v4
        with:
          name: shard-${{ matrix.shard }}
          path: shard-${{ matrix.shard }}.json
  gate:
    needs: falsify
    runs-on: ubuntu-latest
    steps:
      - uses: actions/checkout@v4
      - run: cargo build --release --locked
      - uses: actions/download-artifact@v4
        with:
          pattern: shard-*
          merge-multiple: true
      - name: merge the campaign (fails on a missing or mismatched shard)
        run: |
          "$TUBECERT" plan "$CAMPAIGN" -o campaign.plan.json --quiet
          # Exit 1 (a case failed) goes on: the gate reports it, with its replay command.
          "$TUBECERT" falsify "$CAMPAIGN" campaign.plan.json --cases "$CASES" --seed 1 \
            --merge shard-*.json -o campaign.json --junit falsify-junit.xml || [ $? -eq 1 ]
      - name: certify every scenario (the merged campaign in its certificate)
        env:
          TUBECERT_KEY: ${{ secrets.TUBECERT_KEY }}
        run: |
          if [ -n "$TUBECERT_KEY" ]; then sign="--attest"; else sign="--unsigned"; fi
          "$TUBECERT" gate $SCENARIOS --campaign campaign.json $sign --out-dir certs \
            --junit gate-junit.xml --github
      - uses: actions/upload-artifact@v4
        if: always()
        with:
          name: tubecert
          path: |
            *-junit.xml
            campaign.json
            certs/
            regressions/
