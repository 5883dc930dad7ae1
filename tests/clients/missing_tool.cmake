# Stands in for a client test whose tool is missing: fails with the set-up instruction, so that
# a machine without Node.js reports failures instead of silently skipping the checks.
message(FATAL_ERROR "${MESSAGE}")
