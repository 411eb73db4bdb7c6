# tubecert CI gate for GitLab CI (.gitlab-ci.yml). `parallel:` runs the
# falsification campaign as shards (CI_NODE_INDEX of CI_NODE_TOTAL); the gate
# job merges them, certifies every scenario with the merged campaign in its
# certificate and reports JUnit to GitLab (a failing case carries its replay
# command; its counterexample is kept in regressions/, ready to commit).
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
    - '"$TUBECERT" falsify "$CAMPAIGN" campaign.plan.json --cases "$CASES" --seed 1 --shard "$CI_NODE_INDEX/$CI_NODE_TOTAL" -o "shard-$CI_NODE_INDEX.json" --quiet || [ $? -eq 1 ]'
  artifacts:
    paths: [shard-*.json]
gate:
  stage: gate
  image: rust:latest
  needs: [falsify]
  script:
    - cargo build --release --locked
    - '"$TUBECERT" plan "$CAMPAIGN" -o campaign.plan.json --quiet'
    - '"$TUBECERT" falsify "$CAMPAIGN" campaign.plan.json --cases "$CASES" --seed 1 --merge shard-*.json -o campaign.json --junit falsify-junit.xml || [ $? -eq 1 ]'
    - 'if [ -n "$TUBECERT_KEY" ]; then sign="--attest"; else sign="--unsigned"; fi'
    - '"$TUBECERT" gate $SCENARIOS --campaign campaign.json $sign --out-dir certs --junit gate-junit.xml'
  artifacts:
    when: always
    paths: [campaign.json, certs/, regressions/]
    reports:
      junit: [falsify-junit.xml, gate-junit.xml]
