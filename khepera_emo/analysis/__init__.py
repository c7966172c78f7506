"""Looking at runs: the paper's claims as verdicts, the report (Table 4, Figure 11), a sweep's report, and what a
robot learned and why (inspection)."""
