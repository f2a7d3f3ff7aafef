"""Looking at plans: MeshCat scenes and animations (through Drake) and matplotlib plots."""
