<?xml version="1.0" encoding="UTF-8"?>
<MMM version="2.0">
	<Motion name="subject" synchronized="true">
		<Model path="mmm.xml">
			<ModelProcessorConfig type="Winter"><Height>1.8</Height><Mass>75</Mass></ModelProcessorConfig>
		</Model>
		<Sensors>
			<Sensor type="ModelPose" version="1.0"><Configuration/><Data>
				<Measurement timestep="0"><RootPosition>1 2 3</RootPosition><RootRotation>0 0 1.5</RootRotation></Measurement>
				<Measurement timestep="0.01"><RootPosition>1 2 x</RootPosition><RootRotation>0 0 1.5</RootRotation></Measurement>
			</Data></Sensor>
			<Sensor type="Kinematic" version="1.0"><Configuration><Joint name="BPx_joint"/><Joint name="BPy_joint"/></Configuration><Data>
				<Measurement timestep="0"><JointPosition>0.1 0.2</JointPosition></Measurement>
				<Measurement timestep="0.01"><JointPosition>0.3</JointPosition></Measurement>
			</Data></Sensor>
		</Sensors>
	</Motion>
	<!-- the objects: <Motion name="not a motion"> -->
	<Motion name="cup" type="object">
		<Model path="cup.xml"/>
		<Sensors>
			<Sensor type="MoCapMarker" version="1.0"><Configuration/><Data>
				<Measurement timestep="0"><MarkerPosition name="cup1">1 2 3</MarkerPosition><MarkerPosition name="cup2">4 5 6</MarkerPosition></Measurement>
				<Measurement><MarkerPosition name="cup1">1 2 3</MarkerPosition><Note>kept</Note></Measurement>
			</Data></Sensor>
		</Sensors>
	</Motion>
	<Comments a="&bogus;"><Text>between motions</Text></Comments>
	<Motion name="board" type="object">
		<Sensors><Sensor type="Force"><Data><Measurement timestep="0"><F>1 2 3</F></Measurement></Data></Sensor></Sensors>
	</Motion>
	<Comments><Text>again</Text></Comments>
</MMM>
