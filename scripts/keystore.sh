#!/usr/bin/env bash
# Builds an SROS2 keystore for gearbox_sim with openssl alone (`ros2 security` needs a ROS
# installation). The layout and the documents are those of `ros2 security create_keystore` and
# `create_enclave` (sros2, Jazzy): one ECDSA P-256 CA that is both identity and permissions CA,
# a governance document with sros2's default protection (discovery and liveliness ENCRYPT, RTPS
# SIGN, every topic access controlled with data and metadata ENCRYPT), and per enclave a
# certificate `CN=<enclave>` and a permissions document, both S/MIME signed (.p7s) by the CA.
# Unlike sros2's default (every topic allowed) the permissions name gearbox_sim's topics and
# parameter services in their DDS names (docs/security.md lists them), and --deny-publish takes
# publishing of some of them away. See docs/security.md for the whole story.
#
#   scripts/keystore.sh [OPTIONS] KEYSTORE ENCLAVE...
#
#   KEYSTORE   directory; created with its CA and governance if it has no public/ca.cert.pem
#   ENCLAVE    an enclave name, absolute (`/gearbox/gearbox_sim`); its files go to
#              KEYSTORE/enclaves/gearbox/gearbox_sim (an existing enclave is left alone unless
#              --force)
#
# Options (each applies to every ENCLAVE of the call):
#   --namespace NS        namespace of the gearbox node (default: /)
#   --node NAME           name of the gearbox node, for its parameter services (default:
#                         gearbox_sim)
#   --domains A[-B]       DDS domain id or range of the governance (new keystore) and the
#                         permissions, within 0-230 (default: $ROS_DOMAIN_ID, else 0)
#   --deny-publish TOPIC  deny publishing TOPIC (relative to the namespace, e.g. crack_depth, or
#                         absolute, e.g. /diagnostics); repeatable
#   --topic TOPIC         also allow TOPIC (relative or absolute; e.g. a remapped input);
#                         repeatable
#   --days N              validity of new certificates and permissions, days (default: 3650)
#   --force               replace the files of existing enclaves
#
# Then run the node with
#   ROS_SECURITY_ENABLE=true ROS_SECURITY_STRATEGY=Enforce ROS_SECURITY_KEYSTORE=KEYSTORE \
#       gearbox_sim --ros-args -r __ns:=NS --enclave ENCLAVE
set -euo pipefail

usage() {
    sed -n '2,/^set -euo/p' "$0" | sed -e '$d' -e 's/^# \{0,1\}//' >&2
    exit 2
}
die() {
    echo "keystore.sh: $*" >&2
    exit 2
}

namespace=/
node=gearbox_sim
domains=${ROS_DOMAIN_ID:-0}
days=3650
force=0
deny=()
extra=()
positional=()
while [ "$#" -gt 0 ]; do
    case "$1" in
    --namespace) namespace=${2:?--namespace needs a value}; shift 2 ;;
    --node) node=${2:?--node needs a value}; shift 2 ;;
    --domains) domains=${2:?--domains needs a value}; shift 2 ;;
    --deny-publish) deny+=("${2:?--deny-publish needs a value}"); shift 2 ;;
    --topic) extra+=("${2:?--topic needs a value}"); shift 2 ;;
    --days) days=${2:?--days needs a value}; shift 2 ;;
    --force) force=1; shift ;;
    -h | --help) usage ;;
    --) shift; positional+=("$@"); break ;;
    -*) die "unknown option $1 (see --help)" ;;
    *) positional+=("$1"); shift ;;
    esac
done
[ "${#positional[@]}" -ge 2 ] || die "needs KEYSTORE and at least one ENCLAVE (see --help)"
command -v openssl >/dev/null || die "openssl not found"
keystore=${positional[0]}
enclaves=("${positional[@]:1}")

# Names: rcl's rules for namespaces (enclaves are namespaces), node names, topics.
name_token='[A-Za-z_][A-Za-z0-9_]*'
valid_namespace() { [ "$1" = / ] || [[ $1 =~ ^(/$name_token)+$ ]]; }
valid_namespace "$namespace" || die "--namespace '$namespace' is not an absolute ROS namespace"
[[ $node =~ ^$name_token$ ]] || die "--node '$node' is not a ROS node name"
for e in "${enclaves[@]}"; do
    valid_namespace "$e" || die "enclave '$e' is not valid: an absolute name like /gearbox/sim"
done
[[ $days =~ ^[1-9][0-9]*$ ]] || die "--days '$days' is not a positive integer"
if [[ $domains =~ ^([0-9]+)-([0-9]+)$ ]]; then
    domain_min=${BASH_REMATCH[1]}
    domain_max=${BASH_REMATCH[2]}
elif [[ $domains =~ ^[0-9]+$ ]]; then
    domain_min=$domains
    domain_max=$domains
else
    die "--domains '$domains' is not an id or a range A-B"
fi
# 230, not RTPS's 232: Cyclone DDS (rmw_cyclonedds) takes domain ids up to 230 only, and its
# access control refuses a whole governance or permissions document that names a larger one
# (docs/security.md).
[ "$domain_min" -le "$domain_max" ] && [ "$domain_max" -le 230 ] ||
    die "--domains '$domains' must be within 0-230 (Cyclone DDS's largest domain id is 230), lower bound first"
for t in "${deny[@]}" "${extra[@]}"; do
    [[ $t =~ ^/?$name_token(/$name_token)*$ ]] || die "topic '$t' is not a plain ROS topic name"
done

# A topic's fully qualified name under the namespace.
fqn() {
    case "$1" in
    /*) printf '%s' "$1" ;;
    *) if [ "$namespace" = / ]; then printf '/%s' "$1"; else printf '%s/%s' "$namespace" "$1"; fi ;;
    esac
}
domains_xml() {
    if [ "$domain_min" = "$domain_max" ]; then
        printf '<id>%s</id>' "$domain_min"
    else
        printf '<id_range><min>%s</min><max>%s</max></id_range>' "$domain_min" "$domain_max"
    fi
}
# ISO 8601 UTC for the permissions' validity.
utc() { date -u -d "$1" +%Y-%m-%dT%H:%M:%S; }

sign() { # sign IN OUT: S/MIME clear-signed (detached, text/plain), as sros2 writes it
    openssl smime -sign -text -md sha256 -in "$1" -out "$2" \
        -signer "$keystore/public/permissions_ca.cert.pem" \
        -inkey "$keystore/private/permissions_ca.key.pem"
}

new_keystore() {
    mkdir -p "$keystore/public" "$keystore/private" "$keystore/enclaves"
    chmod 700 "$keystore/private"
    local cnf
    cnf=$(mktemp)
    cat >"$cnf" <<EOF
[req]
prompt = no
distinguished_name = dn
x509_extensions = ca_ext
[dn]
CN = sros2CA
[ca_ext]
basicConstraints = critical, CA:TRUE, pathlen:1
keyUsage = critical, keyCertSign, cRLSign, digitalSignature
subjectKeyIdentifier = hash
EOF
    (umask 077 && openssl genpkey -algorithm EC -pkeyopt ec_paramgen_curve:prime256v1 \
        -out "$keystore/private/ca.key.pem")
    openssl req -new -x509 -config "$cnf" -key "$keystore/private/ca.key.pem" -sha256 \
        -days "$days" -set_serial "0x$(openssl rand -hex 16)" -out "$keystore/public/ca.cert.pem"
    rm -f "$cnf"
    for role in identity_ca permissions_ca; do
        ln -sf ca.cert.pem "$keystore/public/$role.cert.pem"
        ln -sf ca.key.pem "$keystore/private/$role.key.pem"
    done
    cat >"$keystore/enclaves/governance.xml" <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
    xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
    <domain_access_rules>
        <domain_rule>
            <domains>$(domains_xml)</domains>
            <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
            <enable_join_access_control>true</enable_join_access_control>
            <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
            <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
            <rtps_protection_kind>SIGN</rtps_protection_kind>
            <topic_access_rules>
                <topic_rule>
                    <topic_expression>*</topic_expression>
                    <enable_discovery_protection>true</enable_discovery_protection>
                    <enable_liveliness_protection>true</enable_liveliness_protection>
                    <enable_read_access_control>true</enable_read_access_control>
                    <enable_write_access_control>true</enable_write_access_control>
                    <metadata_protection_kind>ENCRYPT</metadata_protection_kind>
                    <data_protection_kind>ENCRYPT</data_protection_kind>
                </topic_rule>
            </topic_access_rules>
        </domain_rule>
    </domain_access_rules>
</dds>
EOF
    sign "$keystore/enclaves/governance.xml" "$keystore/enclaves/governance.p7s"
    echo "keystore.sh: new keystore $keystore (CA $(openssl x509 -noout -fingerprint -sha256 \
        -in "$keystore/public/ca.cert.pem" | cut -d= -f2))" >&2
}

# The DDS names of what gearbox_sim publishes and subscribes (docs/node.md), of the ROS
# infrastructure topics every node uses, and of its parameter services.
topics_xml() {
    local t
    for t in imu/data_raw vibration driven/imu/data_raw driven/vibration fault_features \
        ground_truth spectrum crack_depth load_torque spall_depth chip_length /diagnostics \
        /clock /rosout /parameter_events "${extra[@]}"; do
        printf '                        <topic>rt%s</topic>\n' "$(fqn "$t")"
    done
    printf '                        <topic>ros_discovery_info</topic>\n'
    local node_fqn
    node_fqn=$(fqn "$node")
    for s in describe_parameters get_parameter_types get_parameters list_parameters \
        set_parameters set_parameters_atomically; do
        printf '                        <topic>rq%s/%sRequest</topic>\n' "$node_fqn" "$s"
        printf '                        <topic>rr%s/%sReply</topic>\n' "$node_fqn" "$s"
    done
}

permissions_xml() { # permissions_xml ENCLAVE
    local deny_rule=''
    if [ "${#deny[@]}" -gt 0 ]; then
        local t topics=''
        for t in "${deny[@]}"; do
            topics+="                        <topic>rt$(fqn "$t")</topic>"$'\n'
        done
        # Rules apply in order, the first that matches decides: the deny rule comes first.
        deny_rule="            <deny_rule>
                <domains>$(domains_xml)</domains>
                <publish>
                    <topics>
${topics}                    </topics>
                </publish>
            </deny_rule>"
    fi
    local topics
    topics=$(topics_xml)
    cat <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
    xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
    <permissions>
        <grant name="$1">
            <subject_name>CN=$1</subject_name>
            <validity>
                <not_before>$(utc '1 day ago')</not_before>
                <not_after>$(utc "+$days days")</not_after>
            </validity>
${deny_rule}
            <allow_rule>
                <domains>$(domains_xml)</domains>
                <publish>
                    <topics>
${topics}
                    </topics>
                </publish>
                <subscribe>
                    <topics>
${topics}
                    </topics>
                </subscribe>
            </allow_rule>
            <default>DENY</default>
        </grant>
    </permissions>
</dds>
EOF
}

new_enclave() { # new_enclave ENCLAVE
    local enclave=$1 dir rel
    if [ "$enclave" = / ]; then dir=$keystore/enclaves; else dir=$keystore/enclaves${enclave}; fi
    if [ -f "$dir/cert.pem" ] && [ "$force" = 0 ]; then
        echo "keystore.sh: enclave $enclave exists in $keystore, left alone (--force replaces it)" >&2
        return
    fi
    mkdir -p "$dir"
    rel=$(realpath --relative-to="$dir" "$keystore")
    ln -sfn "$rel/public/identity_ca.cert.pem" "$dir/identity_ca.cert.pem"
    ln -sfn "$rel/public/permissions_ca.cert.pem" "$dir/permissions_ca.cert.pem"
    [ "$enclave" = / ] || ln -sfn "$rel/enclaves/governance.p7s" "$dir/governance.p7s"

    local cnf csr
    cnf=$(mktemp)
    csr=$(mktemp)
    cat >"$cnf" <<EOF
[req]
prompt = no
distinguished_name = dn
[dn]
CN = $enclave
[enclave_ext]
basicConstraints = CA:FALSE
keyUsage = critical, digitalSignature, keyAgreement
subjectKeyIdentifier = hash
authorityKeyIdentifier = keyid
EOF
    # PKCS#8 without a password, as sros2 writes keys (RustDDS reads no encrypted key).
    (umask 077 && openssl genpkey -algorithm EC -pkeyopt ec_paramgen_curve:prime256v1 \
        -out "$dir/key.pem")
    openssl req -new -config "$cnf" -key "$dir/key.pem" -out "$csr"
    openssl x509 -req -in "$csr" -CA "$keystore/public/identity_ca.cert.pem" \
        -CAkey "$keystore/private/identity_ca.key.pem" -set_serial "0x$(openssl rand -hex 16)" \
        -days "$days" -sha256 -extfile "$cnf" -extensions enclave_ext -out "$dir/cert.pem" \
        2>/dev/null
    rm -f "$cnf" "$csr"
    permissions_xml "$enclave" >"$dir/permissions.xml"
    sign "$dir/permissions.xml" "$dir/permissions.p7s"
    local denied=''
    [ "${#deny[@]}" -eq 0 ] || denied=" (publishing denied: ${deny[*]})"
    echo "keystore.sh: enclave $enclave in $dir$denied" >&2
}

if [ ! -f "$keystore/public/ca.cert.pem" ]; then
    new_keystore
fi
for e in "${enclaves[@]}"; do
    new_enclave "$e"
done
