# tubecert CI gate for GitHub Actions (.github/workflows/tubecert.yml).
# The falsification campaign runs as a matrix of shards; the gate job merges
# them (a missing shard or a failing case fails it), then certifies every
# scenario and publishes JUnit, annotations, certificates and attestations.
# Pull requests from forks get no secrets: the gate runs --unsigned there.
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
      - name: falsification shard
        run: |
          "$TUBECERT" plan "$CAMPAIGN" -o campaign.plan.json --quiet
          # Exit 1 (a case failed) still uploads the report: the merge gates.
          "$TUBECERT" falsify "$CAMPAIGN" campaign.plan.json --cases "$CASES" --seed 1 \
            --shard ${{ matrix.shard }}/$SHARDS --format json --quiet \
            > shard-${{ matrix.shard }}.json || [ $? -eq 1 ]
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
      - name: merge the campaign (fails on a failing case or a missing shard)
        run: |
          "$TUBECERT" plan "$CAMPAIGN" -o campaign.plan.json --quiet
          "$TUBECERT" falsify "$CAMPAIGN" campaign.plan.json --cases "$CASES" --seed 1 \
            --merge shard-*.json --junit falsify-junit.xml
      - name: certify every scenario
        env:
          TUBECERT_KEY: ${{ secrets.TUBECERT_KEY }}
        run: |
          if [ -n "$TUBECERT_KEY" ]; then sign="--attest"; else sign="--unsigned"; fi
          "$TUBECERT" gate $SCENARIOS $sign --out-dir certs --junit gate-junit.xml --github
      - uses: actions/upload-artifact@v4
        if: always()
        with:
          name: tubecert
          path: |
            *-junit.xml
            certs/
