"""The components the models are built of (tires, MF 6.1, suspension, road, indices, sensors,
actuators, the command vector, the packed parameters) and the model mismatch a truth may carry."""
