"""toolkit.robot: models, URDFs and the arms."""
