<MMM>
	<Motion name='subject_id_4'>
		<Model><File>mmm.xml</File></Model>
		<ModelProcessorConfig type='Winter'><Height>1.82</Height><Mass>100</Mass></ModelProcessorConfig>
		<JointOrder><Joint name='BLNx_joint'/><Joint name='BLNy_joint'/></JointOrder>
		<MotionFrames>
			<MotionFrame><Timestep>0</Timestep><RootPosition>1142.97 -252.854 973.526</RootPosition><RootRotation>-0.07 -0.02 1.64</RootRotation><JointPosition>-0.61 0.04 </JointPosition><JointVelocity>0 0</JointVelocity></MotionFrame>
			<MotionFrame><Timestep>0.01</Timestep><RootPosition>1143 -252 973</RootPosition><RootRotation>-0.07 -0.02 1.64</RootRotation><JointPosition>-0.6 0.05 </JointPosition></MotionFrame>
		</MotionFrames>
	</Motion>
	<Motion name='subject_id_5'>
		<Model><File>mmm.xml</File></Model>
		<JointOrder><Joint name='BLNx_joint'/><Joint/></JointOrder>
		<MotionFrames>
			<MotionFrame><Timestep>0</Timestep><JointPosition>0.1 0.2</JointPosition></MotionFrame>
			<MotionFrame><Timestep>0</Timestep><JointPosition>0.1 1e999</JointPosition></MotionFrame>
		</MotionFrames>
	</Motion>
</MMM>
