# tubecert CI gate for GitLab CI (.gitlab-ci.yml). `parallel:` runs the
# falsification campaign as shards (CI_NODE_INDEX of CI_NODE_TOTAL); the gate
# job merges them, certifies every scenario and reports JUnit to GitLab.
# Without the masked variable TUBECERT_KEY (forks) the gate runs --unsigned.
stages: [falsify, gate]
variables:
  TUBECERT: ./target/release/tubecert
  SCENARIOS: scenarios/head-on-swap.toml scenarios/paper-robots-2d.toml
  CAMPAIGN: scenarios/head-on-swap.toml
  CASES: "512"
falsify:
  stage: falsify
  image: rust:latest
  parallel: 4
  script:
    - cargo build --release --locked
    - '"$TUBECERT" plan "$CAMPAIGN" -o campaign.plan.json --quiet'
    - '"$TUBECERT" falsify "$CAMPAIGN" campaign.plan.json --cases "$CASES" --seed 1 --shard "$CI_NODE_INDEX/$CI_NODE_TOTAL" --format json --quiet > "shard-$CI_NODE_INDEX.json" || [ $? -eq 1 ]'
  artifacts:
    paths: [shard-*.json]
gate:
  stage: gate
  image: rust:latest
  needs: [falsify]
  script:
    - cargo build --release --locked
    - '"$TUBECERT" plan "$CAMPAIGN" -o campaign.plan.json --quiet'
    - '"$TUBECERT" falsify "$CAMPAIGN" campaign.plan.json --cases "$CASES" --seed 1 --merge shard-*.json --junit falsify-junit.xml'
    - 'if [ -n "$TUBECERT_KEY" ]; then sign="--attest"; else sign="--unsigned"; fi'
    - '"$TUBECERT" gate $SCENARIOS $sign --out-dir certs --junit gate-junit.xml'
  artifacts:
    when: always
    paths: [certs/]
    reports:
      junit: [falsify-junit.xml, gate-junit.xml]
