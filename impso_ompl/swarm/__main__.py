"""``python -m impso_ompl.swarm``: print the parameter table (README.md holds this output)."""

from impso_ompl.swarm.params import markdown_table

print(markdown_table(), end="")
