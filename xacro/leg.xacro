<?xml version="1.0"?>
<!-- One R(RR-RRR)S leg, opened at the five-bar revolute between links i3/i7 and i5, ending at S_i.
     Frames: leg{i}_mount at F_i (x outward radial, z up); the theta1 joint turns about e_i1;
     the theta2/theta3 joint frames at F_i have x = e_i1, y = u_i, z = e_i2 (geometry.py); with a
     per-leg e2_tilt, z = the tilted e_i2 and x = e_i1 projected on the five-bar plane, and S_i
     sits S_offset along that z. -->
<robot xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:macro name="actuated_limit">
    <limit lower="${-2.0 * pi}" upper="${2.0 * pi}" effort="${M['torque_peak']}" velocity="${M['velocity_limit']}"/>
  </xacro:macro>
  <xacro:macro name="passive_limit" params="lower:=${-2.0 * pi} upper:=${2.0 * pi}">
    <limit lower="${lower}" upper="${upper}" effort="0" velocity="${M['velocity_limit']}"/>
  </xacro:macro>

  <xacro:macro name="leg" params="index phi">
    <xacro:property name="i" value="leg${index}"/>
    <!-- GL: this leg's lengths (the set's, or the per-leg ones of X) -->
    <xacro:property name="GL" value="${G if X is None else X['legs'][index - 1]}"/>
    <xacro:property name="ca" value="${cos(G['alpha'])}"/>
    <xacro:property name="sa" value="${sin(G['alpha'])}"/>
    <!-- e_i1 in the mount frame: (-sigma cos alpha, 0, sin alpha) = Ry(gamma) x -->
    <xacro:property name="tilt1" value="${atan2(-sa, -sigma * ca)}"/>
    <xacro:property name="le1" value="${GL['l_e1']}"/>

    <link name="${i}_mount"/>
    <joint name="${i}_mount_fixed" type="fixed">
      <parent link="base_link"/><child link="${i}_mount"/>
      <origin xyz="${GL['mount_xyz'] if X is not None else '%s %s 0' % (G['R_b'] * cos(phi), G['R_b'] * sin(phi))}" rpy="0 0 ${phi}"/>
    </joint>
    <!-- motor i1 is fixed to the base (not part of the moving mass) -->
    <xacro:motor_body name="${i}_motor1" parent="${i}_mount"
        xyz="${GL['motor1_xyz'] if X is not None else '%s 0 %s' % (-(le1 + M['thickness'] / 2.0) * (-sigma * ca), -(le1 + M['thickness'] / 2.0) * sa)}"
        rpy="${GL['motor1_rpy'] if X is not None else '0 %s 0' % (tilt1 + pi / 2.0)}"/>

    <!-- link i1: from the first joint to F_i along e_i1 -->
    <link name="${i}_link1">
      <xacro:tube_inertial m="${I['link1']['mass']}" x0="0" x1="${le1}"/>
      <xacro:x_cylinder x0="0" x1="${le1}" material="aluminium"/>
    </link>
    <joint name="${i}_theta1" type="revolute">
      <parent link="${i}_mount"/><child link="${i}_link1"/>
      <origin xyz="${GL['theta1_xyz'] if X is not None else '%s 0 %s' % (-le1 * (-sigma * ca), -le1 * sa)}"
              rpy="${GL['theta1_rpy'] if X is not None else '0 %s 0' % tilt1}"/>
      <axis xyz="1 0 0"/>
      <xacro:actuated_limit/>
    </joint>
    <!-- motors i2 and i3, coaxial on e_i2 at F_i, stacked on either side of the five-bar plane -->
    <xacro:motor_body name="${i}_motor2" parent="${i}_link1" xyz="${le1} ${-sigma * (M['thickness'] / 2.0 + M['plane_offset'])} 0" rpy="${sigma * pi / 2.0} 0 0"/>
    <xacro:motor_body name="${i}_motor3" parent="${i}_link1" xyz="${le1} ${sigma * (M['thickness'] / 2.0 + M['plane_offset'])} 0" rpy="${sigma * pi / 2.0} 0 0"/>

    <!-- link i2, driven by motor i2 (Appendix A, eq. A.10) -->
    <link name="${i}_link2">
      <xacro:tube_inertial m="${I['link2']['mass']}" x0="0" x1="${GL['l2']}"/>
      <xacro:x_cylinder x0="0" x1="${GL['l2']}" material="carbon"/>
    </link>
    <joint name="${i}_theta2" type="revolute">
      <parent link="${i}_link1"/><child link="${i}_link2"/>
      <origin xyz="${le1} 0 0" rpy="${GL['fivebar_rpy'] if X is not None else '%s 0 0' % (sigma * pi / 2.0)}"/>
      <axis xyz="0 0 1"/>
      <xacro:actuated_limit/>
    </joint>

    <!-- link i3 with its rigid extension i7 behind the elbow: from G_i (x = -l7) to S_i (x = l3) -->
    <link name="${i}_link3">
      <xacro:tube_inertial m="${I['link3']['mass']}" x0="${-GL['l7']}" x1="${GL['l3']}"/>
      <xacro:x_cylinder x0="${-GL['l7']}" x1="${GL['l3']}" material="carbon"/>
    </link>
    <joint name="${i}_elbow" type="revolute">
      <parent link="${i}_link2"/><child link="${i}_link3"/>
      <origin xyz="${GL['l2']} 0 0" rpy="0 0 0"/>
      <axis xyz="0 0 1"/>
      <!-- the angle between s_i2 and s_i7 is pi - q_elbow: limits of Sec. VII-A -->
      <xacro:passive_limit lower="${pi - L['s2_s7_angle'][1]}" upper="${pi - L['s2_s7_angle'][0]}"/>
    </joint>
    <xacro:anchor name="${i}_S_on_link3" parent="${i}_link3" xyz="${GL['l3']} 0 ${GL['S_offset'] if X is not None else 0}"/>
    <xacro:anchor name="${i}_G_on_link3" parent="${i}_link3" xyz="${-GL['l7']} 0 0"/>

    <!-- link i6, driven by motor i3 (Appendix A, eq. A.20) -->
    <link name="${i}_link6">
      <xacro:tube_inertial m="${I['link6']['mass']}" x0="0" x1="${GL['l6']}"/>
      <xacro:x_cylinder x0="0" x1="${GL['l6']}" material="carbon"/>
    </link>
    <joint name="${i}_theta3" type="revolute">
      <parent link="${i}_link1"/><child link="${i}_link6"/>
      <origin xyz="${le1} 0 0" rpy="${GL['fivebar_rpy'] if X is not None else '%s 0 0' % (sigma * pi / 2.0)}"/>
      <axis xyz="0 0 1"/>
      <xacro:actuated_limit/>
    </joint>

    <!-- link i5: from H_i (tip of i6) to the cut revolute at G_i -->
    <link name="${i}_link5">
      <xacro:tube_inertial m="${I['link5']['mass']}" x0="0" x1="${GL['l5']}"/>
      <xacro:x_cylinder x0="0" x1="${GL['l5']}" material="carbon"/>
    </link>
    <joint name="${i}_knee" type="revolute">
      <parent link="${i}_link6"/><child link="${i}_link5"/>
      <origin xyz="${GL['l6']} 0 0" rpy="0 0 0"/>
      <axis xyz="0 0 1"/>
      <xacro:passive_limit/>
    </joint>
    <xacro:anchor name="${i}_G_on_link5" parent="${i}_link5" xyz="${GL['l5']} 0 0"/>

    <xacro:leg_counterweights index="${index}" items="${I['counterweights']}" k="0"/>
  </xacro:macro>

  <!-- recursive loop over the counterweight list of the parameter set -->
  <xacro:macro name="leg_counterweights" params="index items k">
    <xacro:if value="${k &lt; len(items)}">
      <xacro:counterweight name="leg${index}_cw${k}" parent="leg${index}_${items[k]['link']}"
          x="${items[k]['position']}" m="${items[k]['mass']}"/>
      <xacro:leg_counterweights index="${index}" items="${items}" k="${k + 1}"/>
    </xacro:if>
  </xacro:macro>
</robot>
