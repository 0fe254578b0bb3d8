# An example GitHub Actions workflow: gate a mission's plan in CI.
# Copy to .github/workflows/stlplan.yml. Failing formulas are annotated at their line in the
# mission file (--github) and listed per formula in the JUnit report (--junit).
name: stlplan

on:
  push:
  pull_request:

jobs:
  plan-and-verify:
    runs-on: ubuntu-latest
    env:
      MISSION: specs/satellite-mission-1.yaml
      PLAN: satellite-mission-1.plan.json
    steps:
      - uses: actions/checkout@v4
      - uses: actions/setup-python@v5
        with:
          python-version: "3.11"
      - name: Install
        run: pip install "stlplan[all]"   # or: pip install ".[all]" inside this repository
      - name: Check the mission files
        run: mkdir -p reports && stlplan check specs/*.yaml --github --junit reports/check.xml
      - name: Plan
        run: stlplan plan "$MISSION" -o "$PLAN"
      - name: Verify on random exogenous parameters
        run: stlplan verify "$PLAN" --samples 10000 --github --junit reports/verify.xml
      - name: Certify over the whole box
        run: stlplan certify "$PLAN" --time-limit 120 --github --junit reports/certify.xml
      - name: Upload the plan
        if: always()
        uses: actions/upload-artifact@v4
        with:
          name: plan
          path: ${{ env.PLAN }}
      - name: Upload the JUnit reports
        if: always()
        uses: actions/upload-artifact@v4
        with:
          name: junit
          path: reports/*.xml
