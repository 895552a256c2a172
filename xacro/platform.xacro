<?xml version="1.0"?>
<!-- The moving platform on a floating joint, with the three platform revolutes (axis n = z')
     and links i4 ending at S_i. beta_i turns link i4 from the outward radial of d_i. -->
<robot xmlns:xacro="http://www.ros.org/wiki/xacro">
  <!-- A bar of the platform from (x0, y0) in direction a, of length ``length``, in the platform plane:
       visual, and collision unless the set's platform_body is none (limits.platform_body). -->
  <xacro:macro name="platform_bar" params="x0 y0 a length">
    <xacro:property name="org" value="${x0 + length / 2.0 * cos(a)} ${y0 + length / 2.0 * sin(a)} 0"/>
    <visual>
      <origin xyz="${org}" rpy="0 ${pi / 2.0} ${a}"/>
      <geometry><cylinder radius="${rad}" length="${length}"/></geometry>
      <material name="platform"/>
    </visual>
    <xacro:if value="${L['platform_body'] != 'none'}">
      <collision>
        <origin xyz="${org}" rpy="0 ${pi / 2.0} ${a}"/>
        <geometry><cylinder radius="${rad}" length="${length}"/></geometry>
      </collision>
    </xacro:if>
  </xacro:macro>

  <!-- The platform's bodies between its revolutes d_i (limits.platform_body): spokes from the
       centre to each d_i (also drawn for none, visual only), or the triangle of bars d_i d_j;
       and an optional disc under the platform (limits.platform_plate). -->
  <xacro:macro name="platform_bodies">
    <xacro:property name="Rp" value="${G['R_p']}"/>
    <xacro:if value="${L['platform_body'] == 'triangle'}">
      <!-- bar d_i -> d_j: from R_p (cos phi_i, sin phi_i) in direction phi_i + 150 deg -->
      <xacro:platform_bar x0="${Rp}" y0="0" a="${5.0 * pi / 6.0}" length="${Rp * sqrt(3.0)}"/>
      <xacro:platform_bar x0="${Rp * cos(2.0 * pi / 3.0)}" y0="${Rp * sin(2.0 * pi / 3.0)}" a="${3.0 * pi / 2.0}" length="${Rp * sqrt(3.0)}"/>
      <xacro:platform_bar x0="${Rp * cos(4.0 * pi / 3.0)}" y0="${Rp * sin(4.0 * pi / 3.0)}" a="${pi / 6.0}" length="${Rp * sqrt(3.0)}"/>
    </xacro:if>
    <xacro:unless value="${L['platform_body'] == 'triangle'}">
      <xacro:platform_bar x0="0" y0="0" a="0" length="${Rp}"/>
      <xacro:platform_bar x0="0" y0="0" a="${2.0 * pi / 3.0}" length="${Rp}"/>
      <xacro:platform_bar x0="0" y0="0" a="${4.0 * pi / 3.0}" length="${Rp}"/>
    </xacro:unless>
    <xacro:if value="${L['platform_plate'] is not None}">
      <xacro:property name="pl" value="${L['platform_plate']}"/>
      <xacro:property name="pz" value="${-(rad + pl['thickness'] / 2.0)}"/>
      <visual>
        <origin xyz="0 0 ${pz}" rpy="0 0 0"/>
        <geometry><cylinder radius="${pl['radius']}" length="${pl['thickness']}"/></geometry>
        <material name="platform"/>
      </visual>
      <collision>
        <origin xyz="0 0 ${pz}" rpy="0 0 0"/>
        <geometry><cylinder radius="${pl['radius']}" length="${pl['thickness']}"/></geometry>
      </collision>
    </xacro:if>
  </xacro:macro>

  <xacro:macro name="platform_leg" params="index phi">
    <xacro:property name="GL" value="${G if X is None else X['legs'][index - 1]}"/>
    <link name="leg${index}_link4">
      <xacro:tube_inertial m="${I['link4']['mass']}" x0="0" x1="${GL['l4']}"/>
      <xacro:x_cylinder x0="0" x1="${GL['l4']}" material="aluminium"/>
    </link>
    <joint name="leg${index}_beta" type="revolute">
      <parent link="platform"/><child link="leg${index}_link4"/>
      <origin xyz="${GL['d_xyz'] if X is not None else '%s %s 0' % (G['R_p'] * cos(phi), G['R_p'] * sin(phi))}" rpy="${GL['d_rpy'] if X is not None else '0 0 %s' % phi}"/>
      <axis xyz="0 0 1"/>
      <xacro:passive_limit lower="${P['redundancy']['beta_limits'][0]}" upper="${P['redundancy']['beta_limits'][1]}"/>
    </joint>
    <xacro:anchor name="leg${index}_S_on_link4" parent="leg${index}_link4" xyz="${GL['l4']} 0 0"/>
  </xacro:macro>

  <xacro:macro name="platform">
    <xacro:property name="mp" value="${I['platform']['mass']}"/>
    <xacro:property name="Rp" value="${G['R_p']}"/>
    <link name="platform">
      <!-- triangular frame of circumradius R_p: three uniform bars, centroid at O' -->
      <inertial>
        <origin xyz="0 0 0" rpy="0 0 0"/>
        <mass value="${mp}"/>
        <inertia ixx="${mp * Rp * Rp / 4.0}" iyy="${mp * Rp * Rp / 4.0}" izz="${mp * Rp * Rp / 2.0}" ixy="0" ixz="0" iyz="0"/>
      </inertial>
      <xacro:platform_bodies/>
    </link>
    <joint name="platform_floating" type="floating">
      <parent link="base_link"/><child link="platform"/>
      <origin xyz="0 0 0" rpy="0 0 0"/>
    </joint>
    <xacro:platform_leg index="1" phi="0.0"/>
    <xacro:platform_leg index="2" phi="${2.0 * pi / 3.0}"/>
    <xacro:platform_leg index="3" phi="${4.0 * pi / 3.0}"/>
  </xacro:macro>
</robot>
